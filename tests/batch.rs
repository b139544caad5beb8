//! `graspmap batch` (SPEC §12): shards cover every object once, reruns skip finished
//! objects, a bad object fails alone, Slurm and Kubernetes variables pick the shard,
//! manifests override per object, and `map.parquet` holds `map.csv`'s values.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use graspmap::cloud::generate::{write_generated, Shape};
use graspmap::map::pipeline::RadiusSpec;
use graspmap::map::table::{Column, Table};
use graspmap::workflows::batch::{self, BatchOptions, Shard};
use graspmap::{Directions, Inputs};

/// `n` small generated objects in `dir`: apples, cubes and spheres of a few thousand points.
fn objects(dir: &Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let shape = [Shape::Apple, Shape::Cube, Shape::Sphere(0.03)][i % 3];
            let path = dir.join(format!("object{i:02}.ply"));
            write_generated(&path, shape, 1500 + 100 * i).unwrap();
            path
        })
        .collect()
}

fn options(shard: Shard) -> BatchOptions {
    let mut inputs = Inputs::new("");
    inputs.backend = graspmap::Backend::Cpu;
    BatchOptions {
        inputs,
        directions: Directions::Fibonacci(64),
        rolls: 2,
        radius: RadiusSpec::Default,
        parquet: true,
        force: false,
        shard,
    }
}

fn statuses(report: &batch::BatchReport, status: &str) -> BTreeSet<PathBuf> {
    report
        .objects
        .iter()
        .filter(|o| o.status == status)
        .map(|o| o.path.clone())
        .collect()
}

#[test]
fn shards_cover_every_object_exactly_once() {
    let dir = common::tempdir();
    let all: BTreeSet<PathBuf> = objects(dir.path(), 7).into_iter().collect();
    let gathered = batch::gather(&[dir.path().to_path_buf()]).unwrap();
    assert_eq!(gathered.len(), 7);
    // Meshes in a folder are objects too; other files are not.
    let extra = common::tempdir();
    std::fs::write(
        extra.path().join("tet.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(extra.path().join("notes.md"), "not a cloud").unwrap();
    let found = batch::gather(&[extra.path().to_path_buf()]).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].path.ends_with("tet.obj"));
    let out = dir.path().join("out");
    let mut seen = BTreeSet::new();
    for k in 1..=3 {
        let shard = Shard::parse(&format!("{k}/3")).unwrap();
        let report = batch::run(&gathered, &options(shard), &out, &|_| {}).unwrap();
        let done = statuses(&report, "done");
        assert_eq!(done.len(), report.objects.len(), "{report:?}");
        assert!(
            seen.is_disjoint(&done),
            "shard {k} took an object twice: {done:?}"
        );
        seen.extend(done);
        assert!(out.join(format!("batch.{k}-of-3.json")).is_file());
    }
    assert_eq!(seen, all);
    // The sorted order decides: shard 1 of 3 takes objects 0, 3 and 6.
    let first = batch::run(
        &gathered,
        &options(Shard::parse("1/3").unwrap()),
        &out,
        &|_| {},
    )
    .unwrap();
    let names: Vec<String> = first
        .objects
        .iter()
        .map(|o| o.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["object00.ply", "object03.ply", "object06.ply"]);
}

fn modified(dir: &Path) -> Vec<(PathBuf, std::time::SystemTime)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flat_map(|e| {
            let p = e.unwrap().path();
            if p.is_dir() {
                modified(&p)
            } else {
                vec![(p.clone(), p.metadata().unwrap().modified().unwrap())]
            }
        })
        .filter(|(p, _)| !p.to_string_lossy().ends_with("batch.json"))
        .collect();
    files.sort();
    files
}

#[test]
fn a_rerun_touches_no_finished_file_and_other_settings_redo() {
    let dir = common::tempdir();
    objects(dir.path(), 3);
    let gathered = batch::gather(&[dir.path().to_path_buf()]).unwrap();
    let out = dir.path().join("out");
    let first = batch::run(&gathered, &options(Shard::ALL), &out, &|_| {}).unwrap();
    assert_eq!(first.counts["done"], 3);
    let before = modified(&out);
    assert_eq!(
        before.len(),
        9,
        "map.csv, map.json and map.parquet each: {before:?}"
    );
    std::thread::sleep(std::time::Duration::from_millis(20));
    let again = batch::run(&gathered, &options(Shard::ALL), &out, &|_| {}).unwrap();
    assert_eq!(again.counts["skipped"], 3, "{again:?}");
    assert_eq!(again.objects[0].poses, 128);
    assert_eq!(modified(&out), before, "a rerun rewrote a finished file");
    // Other settings, or --force, map again.
    let mut other = options(Shard::ALL);
    other.rolls = 3;
    assert_eq!(
        batch::run(&gathered, &other, &out, &|_| {}).unwrap().counts["done"],
        3
    );
    let mut force = other.clone();
    force.force = true;
    assert_eq!(
        batch::run(&gathered, &force, &out, &|_| {}).unwrap().counts["done"],
        3
    );
    // A map folder without its map.json (a run cut short) is redone.
    std::fs::remove_file(out.join("object01/map.json")).unwrap();
    let cut = batch::run(&gathered, &other, &out, &|_| {}).unwrap();
    assert_eq!(statuses(&cut, "done").len(), 1, "{cut:?}");
}

#[test]
fn a_truncated_ply_fails_alone_and_the_command_exits_1() {
    let dir = common::tempdir();
    let good = objects(dir.path(), 3);
    let bytes = std::fs::read(&good[1]).unwrap();
    let broken = dir.path().join("broken.ply");
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.path().join("out");
    let o = common::cli(["batch"])
        .arg(dir.path())
        .args([
            "--directions",
            "32",
            "--rolls",
            "2",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("broken.ply") && stderr.contains("1 of 4 objects failed"),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch.json")).unwrap()).unwrap();
    let objects = report["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 4);
    for o in objects {
        let is_broken = o["path"].as_str().unwrap().ends_with("broken.ply");
        assert_eq!(
            o["status"],
            if is_broken { "failed" } else { "done" },
            "{o}"
        );
        if is_broken {
            assert!(o["error"].as_str().unwrap().contains("truncated"), "{o}");
            assert!(!out.join("broken/map.csv").exists());
        } else {
            assert!(out
                .join(Path::new(o["out"].as_str().unwrap()).file_name().unwrap())
                .join("map.csv")
                .is_file());
        }
    }
}

#[test]
fn slurm_and_kubernetes_variables_pick_the_shard() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    // A Slurm array --array=5-9: task 7 is the third of five.
    let slurm = env(&[
        ("SLURM_ARRAY_TASK_ID", "7"),
        ("SLURM_ARRAY_TASK_MIN", "5"),
        ("SLURM_ARRAY_TASK_COUNT", "5"),
    ]);
    assert_eq!(
        Shard::from_env(slurm, None).unwrap(),
        Shard { index: 2, count: 5 }
    );
    // A Kubernetes Indexed Job with 4 completions: index 3 is the last.
    let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
    assert_eq!(
        Shard::from_env(k8s, Some(4)).unwrap(),
        Shard { index: 3, count: 4 }
    );
    assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), None)
        .unwrap_err()
        .contains("`shards`"));
    assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "4")]), Some(4)).is_err());
    assert!(Shard::from_env(env(&[]), Some(4))
        .unwrap_err()
        .contains("SLURM_ARRAY_TASK_ID"));
    // Through the binary: the shard's report is named after it.
    let dir = common::tempdir();
    objects(dir.path(), 4);
    let out = dir.path().join("out");
    common::cli(["batch"])
        .arg(dir.path())
        .args(["--shard", "auto", "--directions", "16", "--rolls", "1"])
        .args(["--backend", "cpu", "--quiet", "--out"])
        .arg(&out)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_ARRAY_TASK_MIN", "0")
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .succeeds();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch.2-of-2.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = report["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["path"].as_str().unwrap().rsplit('/').next().unwrap())
        .collect();
    assert_eq!(names, ["object01.ply", "object03.ply"]);
}

#[test]
fn a_manifest_overrides_per_object_and_parquet_equals_the_csv() {
    let dir = common::tempdir();
    let files = objects(dir.path(), 2);
    let manifest = dir.path().join("objects.csv");
    std::fs::write(
        &manifest,
        format!(
            "path,com,peduncle,sample\n{},\"0.001,0.002,0.003\",\"0 1 0\",\n{},,,\n",
            files[0].file_name().unwrap().to_string_lossy(),
            files[1].display()
        ),
    )
    .unwrap();
    let gathered = batch::gather(&[manifest]).unwrap();
    assert_eq!(gathered.len(), 2);
    let out = dir.path().join("out");
    let report = batch::run(&gathered, &options(Shard::ALL), &out, &|_| {}).unwrap();
    assert_eq!(report.counts["done"], 2, "{report:?}");
    let json = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name).join("map.json")).unwrap())
            .unwrap()
    };
    let first = json("object00");
    assert_eq!(first["com_source"], "user");
    assert_eq!(first["com"][2].as_f64().unwrap() as f32, 0.003);
    assert_eq!(first["peduncle"][1], 1.0);
    assert_eq!(json("object01")["peduncle"][2], 1.0);
    // map.parquet, read back through the parquet crate, holds map.csv's typed values.
    for name in ["object00", "object01"] {
        let csv = Table::read_csv(&out.join(name).join("map.csv")).unwrap();
        let parquet = Table::read_parquet(&out.join(name).join("map.parquet")).unwrap();
        assert_eq!(csv, parquet, "{name}");
        assert!(matches!(parquet.get("status"), Some(Column::Text(_))));
        assert!(matches!(parquet.get("pose"), Some(Column::Int(_))));
        assert!(matches!(parquet.get("q_fs"), Some(Column::Float(_))));
        assert_eq!(parquet.rows(), 128);
    }
    // A bad manifest row names its line.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "path,com\nobject00.ply,\"1,2\"\n").unwrap();
    let e = batch::gather(&[bad]).unwrap_err().to_string();
    assert!(e.contains("line 2") && e.contains("com"), "{e}");
}

#[test]
fn gather_where_keeps_a_folders_meshes_and_every_named_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("b.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("a.STL"), "solid a\nendsolid a\n").unwrap();
    std::fs::write(d.join("c.xyz"), "0 0 0\n").unwrap();
    std::fs::write(d.join("masses.csv"), "object,mass_kg\nb,0.1\n").unwrap();
    let meshes = batch::gather_where(&[d.to_path_buf()], graspmap::cloud::is_mesh_format).unwrap();
    let names: Vec<_> = meshes
        .iter()
        .map(|o| o.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["a.STL", "b.obj"]);
    // `gather` takes every readable file of the folder: the cloud and the CSV too.
    assert_eq!(batch::gather(&[d.to_path_buf()]).unwrap().len(), 4);
    // A named file is taken whatever it is (its reader names what is wrong with it).
    let named = batch::gather_where(&[d.join("c.xyz")], graspmap::cloud::is_mesh_format).unwrap();
    assert_eq!(named.len(), 1);
    // Two inputs of one stem would share an output.
    let other = tempfile::tempdir().unwrap();
    std::fs::write(other.path().join("b.ply"), "ply\n").unwrap();
    let e = batch::gather_where(
        &[d.to_path_buf(), other.path().to_path_buf()],
        graspmap::cloud::is_mesh_format,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("same name b") && e.contains("rename one"), "{e}");
}
