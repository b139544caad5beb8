//! Readers and writers: round trips, the same map from every format, meshes, bad files.

mod common;

use std::path::Path;

use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::cloud::{
    encode, load, read_raw, CloudFormat, Encoding, LoadOptions, NormalsMode, PcdData, Units,
};
use graspmap::{Directions, Error, Inputs, Sampling};

const FORMATS: [(&str, CloudFormat); 7] = [
    ("ascii.ply", CloudFormat::Ply(Encoding::Ascii)),
    ("le.ply", CloudFormat::Ply(Encoding::BinaryLe)),
    ("be.ply", CloudFormat::Ply(Encoding::BinaryBe)),
    ("cloud.xyz", CloudFormat::Xyz),
    ("ascii.pcd", CloudFormat::Pcd(PcdData::Ascii)),
    ("binary.pcd", CloudFormat::Pcd(PcdData::Binary)),
    (
        "compressed.pcd",
        CloudFormat::Pcd(PcdData::BinaryCompressed),
    ),
];

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn every_format_round_trips_bit_for_bit() {
    let (points, normals) = generate(Shape::Apple, 500, 0.0005, 3);
    let dir = common::tempdir();
    for (name, format) in FORMATS {
        let path = dir.path().join(name);
        write(&path, &encode(&points, Some(&normals), format));
        let raw = read_raw(&path).unwrap();
        assert_eq!(raw.positions, points, "{name}");
        assert_eq!(raw.normals.as_deref(), Some(&normals[..]), "{name}");
    }
}

#[test]
fn the_same_cloud_in_every_format_gives_the_same_map() {
    let (points, normals) = generate(Shape::Apple, 2000, 0.0, 0);
    let dir = common::tempdir();
    let sampling = Sampling {
        directions: Directions::Fibonacci(64),
        radii: vec![0.045],
        rolls: 4,
    };
    let mut reference: Option<String> = None;
    for (name, format) in FORMATS {
        let path = dir.path().join(name);
        write(&path, &encode(&points, Some(&normals), format));
        let map = graspmap::prepare(&Inputs::new(&path))
            .unwrap()
            .map(&sampling, &|_| {})
            .unwrap();
        let csv = map.to_csv();
        match &reference {
            None => reference = Some(csv),
            Some(r) => assert!(r == &csv, "{name} gives another map"),
        }
    }
}

#[test]
fn ply_reads_any_property_order_extra_properties_types_and_crlf() {
    let dir = common::tempdir();
    let path = dir.path().join("odd.ply");
    let text = "ply\r\nformat ascii 1.0\r\ncomment odd\r\nelement vertex 3\r\nproperty uchar red\r\nproperty double z\r\nproperty float nz\r\nproperty short x\r\nproperty float ny\r\nproperty int y\r\nproperty float nx\r\nelement face 1\r\nproperty list uchar uint vertex_indices\r\nend_header\r\n255 0.5 1 1 0 2 0\r\n0 1.5 1 3 0 4 0\r\n7 2.5 1 5 0 6 0\r\n3 0 1 2\r\n";
    write(&path, text.as_bytes());
    let raw = read_raw(&path).unwrap();
    assert_eq!(
        raw.positions,
        vec![
            Vec3::new(1.0, 2.0, 0.5),
            Vec3::new(3.0, 4.0, 1.5),
            Vec3::new(5.0, 6.0, 2.5)
        ]
    );
    assert_eq!(raw.normals.unwrap()[1], Vec3::Z);
    assert_eq!(raw.faces, vec![[0, 1, 2]]);
}

#[test]
fn binary_ply_with_every_scalar_type() {
    let dir = common::tempdir();
    let path = dir.path().join("types.ply");
    let mut data = b"ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty char a\nproperty ushort b\nproperty uint c\nproperty double x\nproperty float y\nproperty int16 z\nproperty int8 d\nproperty uint8 e\nend_header\n".to_vec();
    for (x, y, z) in [(1.25f64, -2.5f32, 7i16), (-3.0, 4.0, -9)] {
        data.push(0xff);
        data.extend_from_slice(&500u16.to_be_bytes());
        data.extend_from_slice(&70000u32.to_be_bytes());
        data.extend_from_slice(&x.to_be_bytes());
        data.extend_from_slice(&y.to_be_bytes());
        data.extend_from_slice(&z.to_be_bytes());
        data.extend_from_slice(&[1, 2]);
    }
    write(&path, &data);
    let raw = read_raw(&path).unwrap();
    assert_eq!(
        raw.positions,
        vec![Vec3::new(1.25, -2.5, 7.0), Vec3::new(-3.0, 4.0, -9.0)]
    );
}

#[test]
fn xyz_with_commas_comments_and_a_header_naming_columns() {
    let dir = common::tempdir();
    let path = dir.path().join("pts.csv");
    write(
        &path,
        b"# scan\nnz,x,y,z,nx,ny\n1,0.1,0.2,0.3,0,0 # first\n\n1,0.4,0.5,0.6,0,0\n",
    );
    let raw = read_raw(&path).unwrap();
    assert_eq!(
        raw.positions,
        vec![Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.4, 0.5, 0.6)]
    );
    assert_eq!(raw.normals.unwrap(), vec![Vec3::Z, Vec3::Z]);
    let plain = dir.path().join("plain.xyz");
    write(&plain, b"0 0 0\n1 1 1\n");
    assert!(read_raw(&plain).unwrap().normals.is_none());
}

/// A unit cube as 12 triangles wound outward, scaled to 50 mm.
fn cube_mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let v: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) * 0.05)
        .collect();
    let f = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, f)
}

#[test]
fn obj_and_stl_meshes_read_and_sample_alike() {
    let (v, f) = cube_mesh();
    let dir = common::tempdir();
    let mut obj = String::from("# cube\nvn 0 0 1\n");
    v.iter()
        .for_each(|p| obj += &format!("v {} {} {}\n", p.x, p.y, p.z));
    f.iter()
        .for_each(|t| obj += &format!("f {} {}/1 {}//1\n", t[0] + 1, t[1] + 1, t[2] + 1));
    let obj_path = dir.path().join("cube.obj");
    write(&obj_path, obj.as_bytes());
    let mut stl = String::from("solid cube\n");
    let mut bin = vec![0u8; 80];
    bin.extend_from_slice(&(f.len() as u32).to_le_bytes());
    for t in &f {
        stl += "facet normal 0 0 0\nouter loop\n";
        bin.extend_from_slice(&[0u8; 12]);
        for &i in t {
            let p = v[i as usize];
            stl += &format!("vertex {} {} {}\n", p.x, p.y, p.z);
            p.to_array()
                .iter()
                .for_each(|c| bin.extend_from_slice(&c.to_le_bytes()));
        }
        stl += "endloop\nendfacet\n";
        bin.extend_from_slice(&[0, 0]);
    }
    stl += "endsolid cube\n";
    let ascii_path = dir.path().join("cube_ascii.stl");
    let bin_path = dir.path().join("cube_bin.stl");
    write(&ascii_path, stl.as_bytes());
    write(&bin_path, &bin);
    let opts = LoadOptions {
        sample: Some(3000),
        seed: 9,
        ..Default::default()
    };
    let reference = load(&obj_path, &opts).unwrap();
    assert_eq!(reference.com_source, graspmap::cloud::ComSource::MeshVolume);
    assert!(
        (reference.com - Vec3::splat(0.025)).length() < 1e-6,
        "{}",
        reference.com
    );
    for path in [&ascii_path, &bin_path] {
        let raw = read_raw(path).unwrap();
        assert_eq!(raw.positions.len(), 8, "{}", path.display());
        assert_eq!(raw.faces.len(), 12);
        let c = load(path, &opts).unwrap();
        assert_eq!(c.points.len(), 3000);
        assert_eq!(c.normals_source, graspmap::cloud::NormalsSource::Faces);
        assert!((c.com - reference.com).length() < 1e-6);
    }
    // Samples lie on the surface, with outward face normals.
    for (p, n) in reference.points.iter().zip(&reference.normals) {
        let d = *p - Vec3::splat(0.025);
        assert!((d.abs().max_element() - 0.025).abs() < 1e-6, "{p}");
        assert!(n.dot(d) > 0.0 && (n.abs().max_element() - 1.0).abs() < 1e-6);
    }
    // The same seed gives the same points; another seed others.
    assert_eq!(load(&obj_path, &opts).unwrap().points, reference.points);
    assert_ne!(
        load(
            &obj_path,
            &LoadOptions {
                seed: 10,
                ..opts.clone()
            }
        )
        .unwrap()
        .points,
        reference.points
    );
}

#[test]
fn estimated_normals_on_a_sphere_point_outward() {
    let (points, exact) = common::sphere(4000, 0.04);
    let dir = common::tempdir();
    let path = dir.path().join("bare.xyz");
    write(&path, &encode(&points, None, CloudFormat::Xyz));
    let cloud = load(&path, &LoadOptions::default()).unwrap();
    assert_eq!(
        cloud.normals_source,
        graspmap::cloud::NormalsSource::Estimated
    );
    let worst = cloud
        .normals
        .iter()
        .zip(&exact)
        .map(|(a, b)| a.dot(*b))
        .fold(1.0f32, f32::min);
    assert!(worst > 0.99, "worst cosine {worst}");
    let forced = load(
        &path,
        &LoadOptions {
            normals: NormalsMode::File,
            ..Default::default()
        },
    );
    assert!(matches!(forced, Err(Error::BadCloud { .. })));
}

#[test]
fn bad_file_normals_are_replaced_and_counted() {
    let (points, mut normals) = common::sphere(2000, 0.04);
    normals[10] = Vec3::ZERO;
    normals[20] = Vec3::new(f32::NAN, 0.0, 1.0);
    let dir = common::tempdir();
    let path = dir.path().join("bad_normals.ply");
    write(
        &path,
        &encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        ),
    );
    let cloud = load(&path, &LoadOptions::default()).unwrap();
    assert_eq!(cloud.bad_normals, 2);
    assert_eq!(cloud.warnings.len(), 1);
    for i in [10, 20] {
        assert!(
            cloud.normals[i].dot(points[i].normalize()) > 0.99,
            "{i}: {}",
            cloud.normals[i]
        );
    }
}

#[test]
fn millimetres_scale_and_metre_files_of_metres_size_warn() {
    let (points, normals) = common::sphere(500, 40.0);
    let dir = common::tempdir();
    let path = dir.path().join("mm.ply");
    write(
        &path,
        &encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        ),
    );
    let as_m = load(&path, &LoadOptions::default()).unwrap();
    assert!(
        as_m.warnings.iter().any(|w| w.contains("`units` mm")),
        "{:?}",
        as_m.warnings
    );
    let as_mm = load(
        &path,
        &LoadOptions {
            units: Units::Mm,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((as_mm.r_max - 0.04).abs() < 1e-5 && as_mm.warnings.is_empty());
}

fn parse_error(name: &str, bytes: &[u8]) -> String {
    let dir = common::tempdir();
    let path = dir.path().join(name);
    write(&path, bytes);
    let err = load(&path, &LoadOptions::default()).expect_err("a bad file must not load");
    let text = err.to_string();
    assert!(text.contains(name), "the message names the file: {text}");
    text
}

#[test]
fn bad_files_name_the_file_and_the_place() {
    let e = parse_error(
        "hdr.ply",
        b"ply\nformat ascii 1.0\nelement vertex three\nend_header\n",
    );
    assert!(e.contains("header line 3"), "{e}");
    let e = parse_error(
        "nofmt.ply",
        b"ply\nelement vertex 1\nproperty float x\nend_header\n",
    );
    assert!(e.contains("no format"), "{e}");
    let mut truncated = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    truncated.extend_from_slice(&[0u8; 12 * 2 + 5]);
    let e = parse_error("trunc.ply", &truncated);
    assert!(e.contains("vertex 2") && e.contains("truncated"), "{e}");
    let e = parse_error("short.ply", b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n");
    assert!(e.contains("vertex 2") && e.contains("declares 4"), "{e}");
    let e = parse_error("token.ply", b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 abc 1\n");
    assert!(e.contains("line 9") && e.contains("abc"), "{e}");
    let e = parse_error("token.xyz", b"0 0 0\n1 1 1\n2 x 2\n");
    assert!(e.contains("line 3") && e.contains("'x'"), "{e}");
    let e = parse_error("nan.xyz", b"0 0 0\n1 1 1\nnan 2 2\n");
    assert!(e.contains("point 2") && e.contains("not finite"), "{e}");
    let e = parse_error("inf.ply", b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 inf 1\n");
    assert!(e.contains("point 1"), "{e}");
    let e = parse_error("empty.xyz", b"# nothing\n");
    assert!(e.contains("no points"), "{e}");
    let e = parse_error("one.xyz", b"1 2 3\n");
    assert!(e.contains("single point"), "{e}");
    let e = parse_error("same.xyz", b"1 2 3\n1 2 3\n1 2 3\n");
    assert!(e.contains("coincide"), "{e}");
    let e = parse_error(
        "cloud.pcd",
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 3\nDATA binary\n",
    );
    assert!(e.contains("point 0") && e.contains("truncated"), "{e}");
    let e = parse_error("bad.obj", b"v 0 0 0\nv 1 0 zz\n");
    assert!(e.contains("line 2"), "{e}");
    let e = parse_error("cloud.las", b"whatever");
    assert!(e.contains("unknown format"), "{e}");
    let missing = load(
        Path::new("/nonexistent/graspmap.ply"),
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(missing, Error::Io { .. })
            && missing.to_string().contains("/nonexistent/graspmap.ply")
    );
}

/// The points and normals `tests/data/make_fixtures.py` gave Open3D, in f64.
fn open3d_fixture_cloud() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    (0..300)
        .map(|i| {
            let i = i as f64;
            (
                [0.001 * i, 0.05 * (i * 0.1).sin(), 0.05 * (i * 0.1).cos()],
                [(i * 0.2).cos(), (i * 0.2).sin(), 0.0],
            )
        })
        .unzip()
}

#[test]
fn pcd_binary_compressed_written_by_open3d_reads() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let (points, normals) = open3d_fixture_cloud();
    let close = |got: Vec3, want: [f64; 3], tol: f32| {
        (got - Vec3::new(want[0] as f32, want[1] as f32, want[2] as f32))
            .abs()
            .max_element()
            <= tol
    };
    // x y z normal_x normal_y normal_z, field after field, LZF.
    let raw = read_raw(&data.join("open3d_normals_compressed.pcd")).unwrap();
    assert_eq!(raw.positions.len(), 300);
    let got_normals = raw.normals.expect("the file has normals");
    for (k, (p, n)) in points.iter().zip(&normals).enumerate() {
        assert!(
            close(raw.positions[k], *p, 0.0),
            "point {k}: {}",
            raw.positions[k]
        );
        assert!(
            close(got_normals[k], *n, 1e-6),
            "normal {k}: {}",
            got_normals[k]
        );
    }
    // x y z rgb (a packed colour field, skipped).
    let raw = read_raw(&data.join("open3d_colors_compressed.pcd")).unwrap();
    assert!(raw.normals.is_none());
    for (k, p) in points.iter().enumerate() {
        assert!(close(raw.positions[k], *p, 0.0), "point {k}");
    }
}

#[test]
fn damaged_compressed_pcd_names_the_file_and_the_data() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let bytes = std::fs::read(data.join("open3d_normals_compressed.pcd")).unwrap();
    let header_end = bytes
        .windows(23)
        .position(|w| w == b"DATA binary_compressed\n")
        .unwrap()
        + 23;
    let dir = common::tempdir();
    for (name, cut) in [
        ("short.pcd", bytes.len() - 100),
        ("words.pcd", header_end + 6),
    ] {
        let path = dir.path().join(name);
        write(&path, &bytes[..cut]);
        let e = read_raw(&path).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("compressed data"), "{e}");
    }
    // A header whose uncompressed size does not fit its points.
    let mut wrong = bytes.clone();
    wrong[header_end + 4..header_end + 8].copy_from_slice(&100u32.to_le_bytes());
    let path = dir.path().join("size.pcd");
    write(&path, &wrong);
    let e = read_raw(&path).unwrap_err().to_string();
    assert!(e.contains("bytes uncompressed"), "{e}");
}

/// Every input a fuzz target found a panic with (`tests/data/fuzz/`, named
/// `<reader>-<what>.<ext>`) is now an error that names the file.
#[test]
fn fuzz_findings_are_errors_not_panics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let data = std::fs::read(&path).unwrap();
        let e = match name.split('-').next().unwrap() {
            "ply" | "pcd" | "xyz" | "obj" | "stl" => graspmap::cloud::read_bytes(&path, &data)
                .map(|_| ())
                .unwrap_err()
                .to_string(),
            "poses" => graspmap::map::poses_csv::read_poses_from(&path, &data[..])
                .map(|_| ())
                .unwrap_err()
                .to_string(),
            "trials" => graspmap::workflows::validate::read_trials_from(&path, &data[..])
                .map(|_| ())
                .unwrap_err()
                .to_string(),
            "gripper" => graspmap::Gripper::from_toml_str(&path, &String::from_utf8_lossy(&data))
                .map(|_| ())
                .unwrap_err()
                .to_string(),
            "map" => {
                let table = graspmap::map::table::Table::read_csv_from(&path, &data[..]);
                match table {
                    Err(e) => e.to_string(),
                    Ok(t) => graspmap::map::folder::MapTable::from_table(
                        &path,
                        &t,
                        serde_json::Value::Null,
                    )
                    .map(|_| ())
                    .unwrap_err()
                    .to_string(),
                }
            }
            other => panic!("{name}: unknown reader {other}"),
        };
        assert!(e.contains(&name), "{name}: {e}");
        seen += 1;
    }
    assert!(seen >= 1);
}
