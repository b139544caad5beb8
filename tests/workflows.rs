//! The paper's workflows: validation, the paper's qualitative findings, comparison, task
//! adaptation, best grasps and gripper sweeps.

mod common;

use std::path::Path;

use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::cloud::{encode, CloudFormat, Encoding};
use graspmap::map::folder::MapTable;
use graspmap::map::pipeline::ReachCone;
use graspmap::workflows::{best, compare, pearson, validate};
use graspmap::{Directions, GraspMap, Inputs, Pose, Sampling, Status};

fn write_cloud(dir: &Path, name: &str, shape: Shape, n: usize) -> std::path::PathBuf {
    let (points, normals) = generate(shape, n, 0.0, 0);
    let path = dir.join(name);
    std::fs::write(
        &path,
        encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        ),
    )
    .unwrap();
    path
}

fn map_of(path: &Path, sample: Option<usize>, directions: usize, rolls: usize) -> GraspMap {
    let mut inputs = Inputs::new(path);
    inputs.load.sample = sample;
    inputs.backend = graspmap::Backend::Cpu;
    let prepared = graspmap::prepare(&inputs).unwrap();
    let sampling = Sampling {
        directions: Directions::Fibonacci(directions),
        radii: vec![prepared.default_radius()],
        rolls,
    };
    prepared.map(&sampling, &|_| {}).unwrap()
}

fn graspmap(args: &[&str]) -> String {
    common::cli(args).ok()
}

#[test]
fn validation_gives_the_exact_eq6_percentage_with_ties_agreeing() {
    let dir = common::tempdir();
    let size = Vec3::new(0.06, 0.05, 0.04);
    let cloud = dir.path().join("box.ply");
    let (points, normals) = generate(Shape::Box(size), 3700, 0.0, 0);
    std::fs::write(
        &cloud,
        encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        ),
    )
    .unwrap();
    // Across the box's x faces from above: FCA = 1 exactly; 1 m away: empty, FCA = 0.
    let on = Pose::from_axes(Vec3::new(0.0, 0.0, 0.025), Vec3::X, -Vec3::Z);
    let off = Pose::from_axes(Vec3::new(0.0, 0.0, 1.0), Vec3::X, -Vec3::Z);
    let trials = [
        (off, "0,1,5,5"), // Q_PHYS 0 vs 0: agree
        (off, "1,1,5,5"), // 1.0 vs 0: no
        (on, "1,1,5,5"),  // 1.0 vs 1: agree
        (on, "1,1,4,5"),  // 0.9 vs 1: a tie at exactly 0.1 agrees
        (on, "1,1,4,4"),  // 0.8 vs 1: no
        (off, "1,1,1,1"), // 0.2 vs 0: no
        (off, "1,0,5,5"), // unstable, 0 vs 0: agree
    ];
    let mut text = String::from("px,py,pz,qx,qy,qz,qw,q_b,q_s,q_dmg,q_est\n");
    for (p, g) in &trials {
        let (o, q) = (p.origin, p.rotation);
        text += &format!(
            "{},{},{},{},{},{},{},{g}\n",
            o.x, o.y, o.z, q.x, q.y, q.z, q.w
        );
    }
    let trials_path = dir.path().join("trials.csv");
    std::fs::write(&trials_path, &text).unwrap();
    let (trials, _) = validate::read_trials(&trials_path).unwrap();
    let grades = trials.grades.clone().unwrap();
    assert_eq!(
        grades.iter().map(|g| g.q_phys()).collect::<Vec<_>>(),
        vec![0.0, 1.0, 1.0, 0.9, 0.8, 0.2, 0.0]
    );
    let prepared = graspmap::prepare(&Inputs::new(&cloud)).unwrap();
    let (map, v) = validate::validate(&prepared, &trials, "fca", 0.1, &trials_path).unwrap();
    assert!(
        (map.results[2].fca - 1.0).abs() < 1e-6,
        "{}",
        map.results[2].fca
    );
    assert_eq!(v.correlated["fca"], 400.0 / 7.0);
    // Through the CLI: the files, and the same figure.
    let out = dir.path().join("val");
    let printed = graspmap(&[
        "validate",
        cloud.to_str().unwrap(),
        "--trials",
        trials_path.to_str().unwrap(),
        "--measure",
        "fca",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(printed.contains("57.1 %"), "{printed}");
    for f in ["trials.csv", "validation.json", "validation.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let rows = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(
        rows.lines().filter(|l| l.ends_with(",1")).count(),
        4,
        "{rows}"
    );
    // A grade out of range names its line.
    std::fs::write(&trials_path, text.replace("1,1,4,4", "1,1,6,4")).unwrap();
    let e = validate::read_trials(&trials_path).unwrap_err().to_string();
    assert!(e.contains("line 6") && e.contains("q_dmg"), "{e}");
}

struct Findings {
    fca_qfs_r: f64,
    near_far_qfs: (f32, f32),
    near_far_fca: (f32, f32),
    belt_pole_qfsp: (f32, f32),
}

fn findings(map: &GraspMap) -> Findings {
    let fca: Vec<f32> = map.results.iter().map(|r| r.fca).collect();
    let qfs: Vec<f32> = map.results.iter().map(|r| r.q_fs).collect();
    // Force-closure poses, split by how far their contact line passes from the centre of mass.
    let mut fc: Vec<_> = map
        .results
        .iter()
        .filter(|r| r.status == Status::Ok && r.fca > 0.8)
        .collect();
    fc.sort_by(|a, b| a.sd.total_cmp(&b.sd));
    let (near, far) = fc.split_at(fc.len() / 2);
    let mean = |v: &[&graspmap::PoseResult], f: fn(&graspmap::PoseResult) -> f32| {
        v.iter().map(|r| f(r)).sum::<f32>() / v.len().max(1) as f32
    };
    // Q_FSP, best roll per direction, by latitude.
    let com = Vec3::from(map.info.com);
    let rolls = map.info.sampling.rolls.unwrap();
    let (mut belt, mut pole) = (Vec::new(), Vec::new());
    for (k, chunk) in map.results.chunks(rolls).enumerate() {
        let d = (map.poses.poses[k * rolls].origin - com).normalize();
        let best = chunk.iter().map(|r| r.q_fsp).fold(0.0f32, f32::max);
        let lat = d.z.asin().to_degrees().abs();
        if lat < 20.0 {
            belt.push(best);
        } else if lat > 60.0 {
            pole.push(best);
        }
    }
    let avg = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    Findings {
        fca_qfs_r: pearson(&fca, &qfs),
        near_far_qfs: (mean(near, |r| r.q_fs), mean(far, |r| r.q_fs)),
        near_far_fca: (mean(near, |r| r.fca), mean(far, |r| r.fca)),
        belt_pole_qfsp: (avg(&belt), avg(&pole)),
    }
}

#[test]
fn the_papers_qualitative_findings_hold() {
    let dir = common::tempdir();
    let mut objects = vec![
        (
            "generated apple",
            true,
            write_cloud(dir.path(), "apple.ply", Shape::Apple, 20_000),
            None,
        ),
        (
            "generated cube",
            false,
            write_cloud(dir.path(), "cube.ply", Shape::Cube, 20_000),
            None,
        ),
    ];
    if let (Some(apple), Some(cube)) = (
        common::ycb("013_apple.ply"),
        common::ycb("077_rubiks_cube.ply"),
    ) {
        objects.push(("YCB apple", true, apple, Some(20_000)));
        objects.push(("YCB cube", false, cube, Some(20_000)));
    }
    for (name, is_apple, path, sample) in objects {
        let f = findings(&map_of(&path, sample, 1024, 8));
        if is_apple {
            assert!(
                f.fca_qfs_r >= 0.8,
                "{name}: the FCA and Q_FS maps are alike: r = {}",
                f.fca_qfs_r
            );
            let (belt, pole) = f.belt_pole_qfsp;
            assert!(
                belt >= 1.2 * pole,
                "{name}: Q_FSP on the equatorial belt {belt} vs the poles {pole}"
            );
        } else {
            let ((qn, qf), (fnear, ffar)) = (f.near_far_qfs, f.near_far_fca);
            assert!(
                qn > qf + 0.02,
                "{name}: Q_FS near the centre of mass {qn} vs far {qf}"
            );
            // Q_FS falls away from the centre of mass by clearly more than FCA does: the rest is SDL's.
            assert!(
                qn - qf > (fnear - ffar) + 0.02,
                "{name}: FCA near {fnear} vs far {ffar}, Q_FS near {qn} vs far {qf}"
            );
        }
    }
}

#[test]
fn compare_a_map_with_itself_and_refuse_another_grid() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 3000);
    let c = cloud.to_str().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    graspmap(&[
        "map",
        c,
        "--directions",
        "128",
        "--rolls",
        "4",
        "--no-render",
        "--out",
        a.to_str().unwrap(),
    ]);
    graspmap(&[
        "map",
        c,
        "--directions",
        "64",
        "--rolls",
        "4",
        "--no-render",
        "--out",
        b.to_str().unwrap(),
    ]);
    let ta = MapTable::read(&a).unwrap();
    let same = compare::compare_maps(&ta, &ta, "q_fs", 0.1).unwrap();
    assert_eq!(same.agreement_percent, 100.0);
    assert!((same.pearson_r - 1.0).abs() < 1e-9 && same.mean_abs_difference == 0.0);
    assert_eq!(
        same.confusion["ok"]["ok"],
        ta.status.iter().filter(|s| **s == Status::Ok).count()
    );
    let e = compare::compare_maps(&ta, &MapTable::read(&b).unwrap(), "q_fs", 0.1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("same pose grid"), "{e}");
    // An empirical map, pose,quality: agreement and r against a known answer.
    let values = compare::values(&ta, "q_fs").unwrap();
    let mut emp = String::from("pose,quality\n");
    for (i, v) in values.iter().enumerate() {
        let q = if i % 2 == 0 { *v } else { (v - 0.5).abs() };
        emp += &format!("{i},{q}\n");
    }
    let emp_path = dir.path().join("empirical.csv");
    std::fs::write(&emp_path, emp).unwrap();
    let pairs = compare::read_empirical(&emp_path, &ta).unwrap();
    let c = compare::compare_empirical(&ta, &pairs, "q_fs", 0.1).unwrap();
    assert!(
        c.agreement_percent >= 50.0 && c.agreement_percent < 100.0,
        "{}",
        c.agreement_percent
    );
    let out = dir.path().join("cmp");
    let printed = graspmap(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        printed.contains("100.0 %") && printed.contains("Pearson r: 1.0000"),
        "{printed}"
    );
    assert!(out.join("comparison.json").exists() && out.join("comparison.png").exists());
    let stderr = common::cli(["compare"]).args([&a, &b]).fails();
    assert!(stderr.contains("same pose grid"), "{stderr}");
}

#[test]
fn a_table_collides_from_below_and_the_reach_cone_marks_exactly_the_poses_outside() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 4000);
    let (points, _) = generate(Shape::Apple, 4000, 0.0, 0);
    let floor = points.iter().map(|p| p.z).fold(f32::INFINITY, f32::min) - 0.003;
    let table: Vec<Vec3> = (0..80 * 80)
        .map(|i| {
            Vec3::new(
                (i % 80) as f32 * 0.004 - 0.16,
                (i / 80) as f32 * 0.004 - 0.16,
                floor,
            )
        })
        .collect();
    let table_path = dir.path().join("table.xyz");
    std::fs::write(&table_path, encode(&table, None, CloudFormat::Xyz)).unwrap();
    let under = dir.path().join("under");
    graspmap(&[
        "map",
        cloud.to_str().unwrap(),
        "--obstacles",
        table_path.to_str().unwrap(),
        "--directions",
        "256",
        "--rolls",
        "4",
        "--no-render",
        "--out",
        under.to_str().unwrap(),
    ]);
    let t = MapTable::read(&under).unwrap();
    let mut from_below = 0;
    for (p, s) in t.poses.iter().zip(&t.status) {
        // From below, the palm (30 mm behind the wrist) reaches through the table.
        if p.frame().a.z > 0.7 {
            assert_eq!(
                *s,
                Status::Collision,
                "a pose approaching from below must hit the table"
            );
            from_below += 1;
        }
    }
    assert!(from_below > 100 && t.status.contains(&Status::Ok));
    let out = dir.path().join("cone");
    graspmap(&[
        "map",
        cloud.to_str().unwrap(),
        "--reach-cone",
        "0,0,1,100",
        "--directions",
        "256",
        "--rolls",
        "4",
        "--no-render",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = MapTable::read(&out).unwrap();
    let cone = ReachCone::parse("0,0,1,100").unwrap();
    let com = t.com().unwrap();
    for (p, s) in t.poses.iter().zip(&t.status) {
        assert_eq!(
            *s == Status::Unreachable,
            !cone.contains(com, p.origin),
            "pose at {} ({s:?})",
            p.origin
        );
    }
    assert!(t.status.contains(&Status::Ok) && t.status.contains(&Status::Unreachable));
    assert_eq!(
        t.json["summary"]["counts"]["unreachable"],
        t.status
            .iter()
            .filter(|s| **s == Status::Unreachable)
            .count()
    );
}

fn read_npy(path: &Path) -> (Vec<usize>, Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(
        header.contains("'descr': '<f4'") && header.contains("'fortran_order': False"),
        "{header}"
    );
    assert_eq!((10 + len) % 64, 0, "the data starts 64-byte aligned");
    let shape_text = header
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let shape: Vec<usize> = shape_text
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let data: Vec<f32> = bytes[10 + len..]
        .chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(data.len(), shape.iter().product::<usize>());
    (shape, data)
}

#[test]
fn best_grasps_are_sorted_thinned_and_exported() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 4000);
    let m = dir.path().join("m");
    graspmap(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "256",
        "--rolls",
        "8",
        "--no-render",
        "--out",
        m.to_str().unwrap(),
    ]);
    let t = MapTable::read(&m).unwrap();
    let score = t.column("q_fsp").unwrap();
    let plain = best::best(
        &t,
        &best::BestOptions {
            measure: "q_fsp".into(),
            top: 12,
            min_distance: None,
        },
    )
    .unwrap();
    assert_eq!(plain.len(), 12);
    assert!(plain.windows(2).all(|w| score[w[0]] >= score[w[1]]));
    let top = score
        .iter()
        .zip(&t.status)
        .filter(|(_, s)| **s == Status::Ok)
        .map(|(v, _)| *v)
        .fold(0.0f32, f32::max);
    assert_eq!(score[plain[0]], top);
    let d = 0.03;
    let thinned = best::best(
        &t,
        &best::BestOptions {
            measure: "q_fsp".into(),
            top: 12,
            min_distance: Some(d),
        },
    )
    .unwrap();
    assert!(thinned.windows(2).all(|w| score[w[0]] >= score[w[1]]));
    for (k, &i) in thinned.iter().enumerate() {
        for &j in &thinned[..k] {
            let (a, b) = (&t.poses[i], &t.poses[j]);
            let angle = 2.0 * a.rotation.dot(b.rotation).abs().min(1.0).acos();
            assert!(
                a.origin.distance(b.origin) > d || angle.to_degrees() > 15.0,
                "poses {i} and {j} are too close"
            );
        }
    }
    let out = dir.path().join("best");
    graspmap(&[
        "best",
        m.to_str().unwrap(),
        "--top",
        "7",
        "--min-distance",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (shape, rows) = read_npy(&out.join("best_graspnet.npy"));
    assert_eq!(shape, vec![7, 17]);
    let (shape, mats) = read_npy(&out.join("best_poses.npy"));
    assert_eq!(shape, vec![7, 4, 4]);
    let csv = std::fs::read_to_string(out.join("best.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8);
    let first: Vec<f32> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(rows[0], first[15], "graspnet score is the ranking measure");
    // graspnet's rotation has the approach as its first column; our matrix has it third.
    let approach = Vec3::new(first[9], first[10], first[11]);
    assert!((Vec3::new(rows[4], rows[7], rows[10]) - approach).length() < 1e-6);
    assert!((Vec3::new(mats[2], mats[6], mats[10]) - approach).length() < 1e-6);
    assert_eq!(&mats[12..16], &[0.0, 0.0, 0.0, 1.0]);
    assert!(
        (mats[3] - first[2]).abs() < 1e-7,
        "translation column is the wrist position"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    assert_eq!(json["grasps"].as_array().unwrap().len(), 7);
}

#[test]
fn widening_the_opening_makes_the_apple_graspable() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 4000);
    let out = dir.path().join("sweep");
    graspmap(&[
        "gripper-sweep",
        cloud.to_str().unwrap(),
        "--vary",
        "opening=0.05:0.12:8",
        "--directions",
        "256",
        "--rolls",
        "4",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<(f32, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].trim_matches('"')
                    .trim_start_matches("opening=")
                    .parse()
                    .unwrap(),
                f[1].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 8);
    assert_eq!(rows[0].0, 0.05);
    for (opening, fraction) in &rows {
        if *opening < 0.07 {
            assert!(
                *fraction < 0.02,
                "opening {opening}: {fraction} of poses graspable while narrower than the apple"
            );
        }
    }
    assert!(
        rows[7].1 > 0.8,
        "the widest opening covers most poses: {}",
        rows[7].1
    );
    for f in ["sweep.md", "sweep.png", "opening=0.12/map.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn radius_auto_keeps_the_innermost_ok_shell_of_each_direction_and_roll() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 4000);
    let mut inputs = Inputs::new(&cloud);
    inputs.backend = graspmap::Backend::Cpu;
    let prepared = graspmap::prepare(&inputs).unwrap();
    let (directions, rolls, step) = (Directions::Fibonacci(128), 4, 0.004);
    let radii = prepared.auto_radii(step).unwrap();
    assert!(radii.len() >= 3 && (radii[1] - radii[0] - step).abs() < 1e-6);
    // From the palm touching the innermost point to the fingertips touching the sphere of
    // R_max.
    let pad = graspmap::Gripper::default().pad();
    let outer = prepared.cloud.r_max + pad.z0 + pad.length;
    assert_eq!(*radii.last().unwrap(), outer);
    let all = prepared
        .map(
            &Sampling {
                directions,
                radii: radii.clone(),
                rolls,
            },
            &|_| {},
        )
        .unwrap();
    let auto = prepared.map_auto(directions, rolls, step, &|_| {}).unwrap();
    let per_shell = 128 * rolls;
    assert_eq!(auto.results.len(), per_shell);
    assert_eq!(auto.poses.extra_header, vec!["radius".to_string()]);
    let mut moved_in = 0;
    for i in 0..per_shell {
        let shell = (0..radii.len())
            .find(|&s| all.results[s * per_shell + i].status == Status::Ok)
            .unwrap_or(radii.len() - 1);
        assert_eq!(
            auto.results[i],
            all.results[shell * per_shell + i],
            "pose {i}"
        );
        assert_eq!(auto.poses.extra[i][0].parse::<f32>().unwrap(), radii[shell]);
        assert!(
            (auto.poses.poses[i]
                .origin
                .distance(Vec3::from(auto.info.com))
                - radii[shell])
                .abs()
                < 1e-5
        );
        moved_in += (shell + 1 < radii.len()) as usize;
    }
    assert!(
        moved_in > 0,
        "some poses find contact before the outermost shell"
    );
}

#[test]
fn the_sweep_table_escapes_what_needs_escaping() {
    use graspmap::workflows::sweep::{tables, VariantSummary};
    let row = |variant: &str| VariantSummary {
        variant: variant.into(),
        gripper: graspmap::Gripper::default(),
        graspable_fraction: 0.25,
        mean: 0.5,
        max: 0.75,
        ok: 3,
        poses: 12,
    };
    let names = ["opening=0.05", "a \"quoted\", odd name", "plain"];
    let rows: Vec<VariantSummary> = names.iter().map(|n| row(n)).collect();
    let (csv, _) = tables(&rows, "q_fs", 0.5);
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    assert_eq!(
        reader.headers().unwrap().iter().collect::<Vec<_>>(),
        [
            "variant",
            "graspable_fraction",
            "mean_q_fs",
            "max_q_fs",
            "ok",
            "poses"
        ]
    );
    let read: Vec<String> = reader
        .records()
        .map(|r| r.unwrap()[0].to_string())
        .collect();
    assert_eq!(read, names);
}

#[test]
fn validation_of_executed_trials_ranks_measures_as_counted_by_hand() {
    let dir = common::tempdir();
    let cloud = write_cloud(dir.path(), "apple.ply", Shape::Apple, 2000);
    let map = map_of(&cloud, None, 48, 2);
    // A hand-made outcome: every third pose, and the poses of high FCA, held; every
    // seventh blocked (not executed as mapped).
    let held: Vec<bool> = (0..map.results.len())
        .map(|i| i % 3 == 0 || map.results[i].fca > 0.6)
        .collect();
    let blocked: Vec<bool> = (0..map.results.len()).map(|i| i % 7 == 3).collect();
    let mut text = String::from("pose,px,py,pz,qx,qy,qz,qw,held,stable,blocked\n");
    for (i, p) in map.poses.poses.iter().enumerate() {
        let (o, q) = (p.origin, p.rotation);
        text += &format!(
            "{i},{},{},{},{},{},{},{},{},{},{}\n",
            o.x, o.y, o.z, q.x, q.y, q.z, q.w, held[i] as u8, held[i] as u8, blocked[i] as u8
        );
    }
    let trials = dir.path().join("trials.csv");
    std::fs::write(&trials, &text).unwrap();
    let out = dir.path().join("v");
    let printed = graspmap(&[
        "validate",
        cloud.to_str().unwrap(),
        "--trials",
        trials.to_str().unwrap(),
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(printed.contains("executed ok"), "{printed}");
    assert!(
        !out.join("validation.png").exists(),
        "no grades, no Eq. 6 plot"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("validation.json")).unwrap())
            .unwrap();
    assert!(v.get("correlated").is_none(), "{v}");
    let o = &v["outcomes"];
    // By hand: the executed ok trials, FCA's pairwise AUC and its top k.
    let rows: Vec<usize> = (0..held.len())
        .filter(|&i| !blocked[i] && map.results[i].status == Status::Ok)
        .collect();
    assert_eq!(o["executed_ok"], rows.len());
    assert_eq!(o["blocked"], blocked.iter().filter(|&&b| b).count());
    let random = rows.iter().filter(|&&i| held[i]).count() as f64 / rows.len() as f64;
    assert!((o["random_ok"].as_f64().unwrap() - random).abs() < 1e-12);
    let fca = |i: usize| map.results[i].fca;
    let (mut wins, mut pairs) = (0.0, 0.0);
    for &i in &rows {
        for &j in &rows {
            if held[i] && !held[j] {
                pairs += 1.0;
                wins += if fca(i) > fca(j) {
                    1.0
                } else if fca(i) == fca(j) {
                    0.5
                } else {
                    0.0
                };
            }
        }
    }
    let auc = o["held"]["fca"]["auc"].as_f64().unwrap();
    assert!(
        (auc - wins / pairs).abs() < 1e-9,
        "{auc} vs {}",
        wins / pairs
    );
    assert!(auc > 0.5, "FCA > 0.6 is held by construction: {auc}");
    let mut ranked = rows.clone();
    ranked.sort_by(|&a, &b| fca(b).total_cmp(&fca(a)).then(a.cmp(&b)));
    for k in [1usize, 5, 10, 20] {
        let by_hand = ranked[..k].iter().filter(|&&i| held[i]).count() as f64 / k as f64;
        let got = o["held"]["fca"]["top"][k.to_string()].as_f64().unwrap();
        assert!((got - by_hand).abs() < 1e-12, "top {k}: {got} vs {by_hand}");
    }
    // The output trials carry the outcome beside the rescored status and measures.
    let rows_out = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert!(rows_out.starts_with("trial,px,py,pz,qx,qy,qz,qw,held,stable,blocked,status,"));
    // A trials file with neither outcome nor grades names what it needs.
    std::fs::write(&trials, "px,py,pz,qx,qy,qz,qw\n0,0,0,0,0,0,1\n").unwrap();
    let e = validate::read_trials(&trials).unwrap_err().to_string();
    assert!(e.contains("held") && e.contains("q_dmg"), "{e}");
}

/// A trials file of `n` pick trials of object `name` whose outcome follows a logistic law of
/// `tip_depth` and `opposition` (seeded), with the other holding columns random.
fn synthetic_trials(dir: &std::path::Path, name: &str, n: usize, seed: u64) -> std::path::PathBuf {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut text = String::from(
        "pose,px,py,pz,qx,qy,qz,qw,held,stable,blocked,status,tau_g,grip_ratio,tip_depth,opposition,torque_ratio,mu_min,object\n",
    );
    for i in 0..n {
        let mut u = || next();
        let tip: f64 = 0.06 * u();
        let opp: f64 = 2.0 * u() - 1.0;
        let (tau, grip, torque, mu) = (0.05 * u(), 1.0 + 20.0 * u(), 5.0 * u(), u());
        let z = 3.0 * ((tip + 0.002).ln() + 4.0) + 2.0 * opp;
        let held = u() < 1.0 / (1.0 + (-z).exp());
        let blocked = i % 17 == 0;
        text += &format!(
            "{i},0,0,0,0,0,0,1,{},0,{},ok,{tau},{grip},{tip},{opp},{torque},{mu},{name}\n",
            held as u8, blocked as u8
        );
    }
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn calibrate_recovers_a_logistic_law_and_judges_it_on_unseen_objects() {
    use graspmap::score::hold::{hold_probability, HoldModel};
    use graspmap::workflows::calibrate::{calibrate_files, read_trials, CalibrateOptions};
    let dir = common::tempdir();
    let files: Vec<_> = (0..4)
        .map(|k| synthetic_trials(dir.path(), &format!("object{k}"), 600, k))
        .collect();
    let options = CalibrateOptions {
        features: vec!["tip_depth".into(), "opposition".into()],
        l2: 1.0,
        command: "test".into(),
    };
    let out = dir.path().join("model.json");
    let doc = calibrate_files(&files, &out, &options).unwrap();
    // Blocked trials are left out; every object is judged by a model of the others.
    let t = read_trials(&files, &options.features).unwrap();
    assert_eq!(t.held.len(), 4 * (600 - 600usize.div_ceil(17)));
    let loo = &doc["validation"]["leave_one_object_out"];
    assert_eq!(loo["objects"].as_object().unwrap().len(), 4);
    let median = loo["median_auc"].as_f64().unwrap();
    assert!(median > 0.8, "median AUC {median}");
    // The fitted law: log(tip + 2 mm) weighs 3 and opposition 2 on the raw scale.
    let model = HoldModel::read(&out).unwrap();
    let raw = |k: usize| model.terms[k].weight / model.terms[k].scale;
    assert!(
        (raw(0) - 3.0).abs() < 0.5 && (raw(1) - 2.0).abs() < 0.5,
        "{} {}",
        raw(0),
        raw(1)
    );
    let p = |tip: f32, opp: f32| {
        hold_probability(&model, &[0.0, 0.0, tip, opp, 0.0, 0.0, 0.0, 0.0, 0.0])
    };
    let z = 3.0 * ((0.03f32 + 0.002).ln() + 4.0) + 2.0 * 0.5;
    assert!((p(0.03, 0.5) - 1.0 / (1.0 + (-z).exp())).abs() < 0.05);
    // The same trials give the same file.
    let again = dir.path().join("again.json");
    calibrate_files(&files, &again, &options).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    // Bad input: a missing feature column, one outcome only.
    let e = read_trials(&files, &["width".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("object0.csv") && e.contains("no column width"),
        "{e}"
    );
    let all_held = dir.path().join("held.csv");
    std::fs::write(
        &all_held,
        "held,tip_depth,opposition\n1,0.01,1\n1,0.02,0.9\n",
    )
    .unwrap();
    let e = calibrate_files(&[all_held], &dir.path().join("x.json"), &options).unwrap_err();
    assert!(
        e.to_string().contains("held and trials that dropped"),
        "{e}"
    );
    assert!(!dir.path().join("x.json").exists());
}
