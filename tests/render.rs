//! Pictures: pixel checks on synthetic maps, the GPU picture against its CPU twin, the
//! flat projections, the PLY export and the figure set.

mod common;

use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::render::colormap::lut_index;
use graspmap::render::field::{direction, DirectionValue};
use graspmap::render::view::to_byte;
use graspmap::render::{self, Colormap, Field, MapScene, Picture, Projection, RenderOptions};
use graspmap::{Backend, Directions, Inputs, Sampling};

fn synthetic(f: impl Fn(Vec3) -> Option<f32>, points: Vec<Vec3>, normals: Vec<Vec3>) -> MapScene {
    let dirs = Directions::Fibonacci(4096);
    let values = (0..dirs.count()).map(|k| {
        let d = dirs.direction(k);
        DirectionValue {
            direction: d,
            value: f(d),
        }
    });
    MapScene {
        values: values.collect(),
        com: Vec3::ZERO,
        radius: 0.05,
        radii: graspmap::render::scene::splat_radii(&points),
        points,
        normals,
        rolls: 1,
        hand: Vec::new(),
        best_hand: Vec::new(),
    }
}

fn front(projection: Projection) -> RenderOptions {
    RenderOptions {
        views: vec![(0.0, 0.0)],
        projection,
        title: "test".into(),
        ..Default::default()
    }
}

fn luminance(c: [u8; 3]) -> f32 {
    0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32
}

fn view_pixel(p: &Picture, fx: f32, fy: f32) -> [u8; 3] {
    let r = p.views[0];
    p.pixel(
        r.x + (fx * r.w as f32) as usize,
        r.y + (fy * r.h as f32) as usize,
    )
}

#[test]
fn a_map_good_only_where_x_is_positive_is_bright_on_the_right_from_the_front() {
    let scene = synthetic(|d| Some(if d.x > 0.0 { 1.0 } else { 0.0 }), vec![], vec![]);
    let p = render::render(&scene, &front(Projection::Sphere), Backend::Cpu, None).unwrap();
    for fy in [0.35, 0.5, 0.65] {
        let (left, right) = (view_pixel(&p, 0.4, fy), view_pixel(&p, 0.6, fy));
        assert!(
            luminance(right) > luminance(left) + 100.0,
            "right {right:?} vs left {left:?}"
        );
    }
    // Grey where no pose is ok.
    let grey = synthetic(|d| (d.x > 0.0).then_some(1.0), vec![], vec![]);
    let p = render::render(&grey, &front(Projection::Sphere), Backend::Cpu, None).unwrap();
    let left = view_pixel(&p, 0.4, 0.5);
    assert!(
        left[0] == left[1] && left[1] == left[2] && left[0] > 60,
        "grey expected, got {left:?}"
    );
    let right = view_pixel(&p, 0.6, 0.5);
    assert!(
        right[2] < right[1],
        "viridis yellow expected, got {right:?}"
    );
}

#[test]
fn the_colour_bar_ends_are_the_colormaps_zero_and_one() {
    let scene = synthetic(|d| Some((d.z + 1.0) / 2.0), vec![], vec![]);
    for cmap in [Colormap::Viridis, Colormap::Turbo, Colormap::Gray] {
        let options = RenderOptions {
            colormap: cmap,
            ..front(Projection::Sphere)
        };
        let p = render::render(&scene, &options, Backend::Cpu, None).unwrap();
        let lut = cmap.table();
        let b = p.bar;
        let (top, bottom) = (
            p.pixel(b.x + b.w / 2, b.y),
            p.pixel(b.x + b.w / 2, b.y + b.h - 1),
        );
        assert_eq!(top, lut[255].map(to_byte), "{cmap:?} at 1");
        assert_eq!(bottom, lut[0].map(to_byte), "{cmap:?} at 0");
    }
}

#[test]
fn equirect_and_mollweide_pixels_have_the_map_value_of_their_direction() {
    let f = |d: Vec3| (d.z + 1.0) / 2.0 * 0.8 + 0.1 * (d.x + 1.0) / 2.0;
    let scene = synthetic(|d| Some(f(d)), vec![], vec![]);
    let lut = Colormap::Viridis.table();
    for projection in [Projection::Equirect, Projection::Mollweide] {
        let p = render::render(&scene, &front(projection), Backend::Cpu, None).unwrap();
        let r = p.views[0];
        let mut checked = 0;
        for (fx, fy) in [(0.3, 0.3), (0.5, 0.5), (0.7, 0.6), (0.45, 0.8), (0.6, 0.2)] {
            let (x, y) = ((fx * r.w as f32) as usize, (fy * r.h as f32) as usize);
            let Some((lon, lat)) = render::panel_lonlat(projection, x, y, r.w, r.h) else {
                continue;
            };
            let expected = lut[lut_index(f(direction(lon, lat)))].map(to_byte);
            let got = p.pixel(r.x + x, r.y + y);
            for c in 0..3 {
                assert!(
                    (got[c] as i32 - expected[c] as i32).abs() <= 6,
                    "{projection:?} at lon {lon} lat {lat}: {got:?} vs {expected:?}"
                );
            }
            checked += 1;
        }
        assert!(checked >= 4);
    }
    // Outside Mollweide's ellipse is background.
    let p = render::render(&scene, &front(Projection::Mollweide), Backend::Cpu, None).unwrap();
    let r = p.views[0];
    assert_eq!(p.pixel(r.x + 2, r.y + 2), [255, 255, 255]);
}

fn apple_scene(measure: &str) -> MapScene {
    let (points, normals) = generate(Shape::Apple, 4000, 0.0, 0);
    let dir = common::tempdir();
    let path = dir.path().join("apple.ply");
    std::fs::write(
        &path,
        graspmap::cloud::encode(
            &points,
            Some(&normals),
            graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
        ),
    )
    .unwrap();
    let mut inputs = Inputs::new(&path);
    inputs.backend = Backend::Cpu;
    let prepared = graspmap::prepare(&inputs).unwrap();
    let sampling = Sampling {
        directions: Directions::Fibonacci(1024),
        radii: vec![prepared.default_radius()],
        rolls: 4,
    };
    let map = prepared.map(&sampling, &|_| {}).unwrap();
    MapScene::from_map(&map, &points, &normals, measure, render::Aggregate::Max, 0).unwrap()
}

#[test]
fn gpu_and_cpu_pictures_agree() {
    if !common::gpu_or_skip("the GPU picture test") {
        return;
    }
    let scene = apple_scene("q_fs");
    for (cut, views) in [
        (false, vec![(30.0, 20.0)]),
        (true, vec![(0.0, 0.0), (120.0, -30.0)]),
    ] {
        let options = RenderOptions {
            cut,
            views,
            title: "gpu vs cpu".into(),
            ..Default::default()
        };
        let cpu = render::render(&scene, &options, Backend::Cpu, None).unwrap();
        let gpu = render::render(&scene, &options, Backend::Gpu, None).unwrap();
        assert_ne!(gpu.engine, "cpu");
        let diffs: Vec<u8> = cpu
            .rgba
            .iter()
            .zip(&gpu.rgba)
            .map(|(a, b)| a.abs_diff(*b))
            .collect();
        let mean = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
        let close = diffs
            .chunks(4)
            .filter(|px| px.iter().all(|&d| d <= 8))
            .count() as f64
            / (diffs.len() / 4) as f64;
        let exact = diffs
            .chunks(4)
            .filter(|px| px.iter().all(|&d| d == 0))
            .count() as f64
            / (diffs.len() / 4) as f64;
        assert!(
            mean < 2.0,
            "cut {cut}: mean absolute difference {mean:.3}/255"
        );
        assert!(
            close >= 0.99,
            "cut {cut}: only {:.2} % of pixels within 8/255",
            close * 100.0
        );
        // Stricter than the bounds above: the twins compute the same picture, so all but
        // rounding cases at disc and sphere edges are identical (98.6–99.9 % on lavapipe).
        assert!(
            exact >= 0.95,
            "cut {cut}: only {:.2} % of pixels identical",
            exact * 100.0
        );
    }
}

#[test]
fn the_ply_export_reads_back_with_its_colours() {
    let scene = apple_scene("fca");
    let dir = common::tempdir();
    let path = dir.path().join("map.ply");
    let lut = Colormap::Viridis.table();
    let field = Field::new(&scene.values);
    render::export_ply(&path, &scene, &field, &lut).unwrap();
    let raw = graspmap::cloud::read_raw(&path).unwrap();
    let sphere_vertices = 65 * 128;
    assert_eq!(raw.positions.len(), sphere_vertices + scene.points.len());
    assert_eq!(raw.faces.len(), 2 * 64 * 128);
    let colors = raw.colors.expect("colours read back");
    assert_eq!(colors.len(), raw.positions.len());
    for (p, c) in raw
        .positions
        .iter()
        .zip(&colors)
        .take(sphere_vertices)
        .step_by(97)
    {
        assert!(((*p - scene.com).length() - scene.radius).abs() < 1e-5);
        assert_eq!(
            *c,
            render::flat_color(&field, &lut, (*p - scene.com).normalize())
        );
    }
    assert_eq!(
        colors[sphere_vertices],
        graspmap::render::view::OBJECT_COLOR.map(to_byte)
    );
}

#[test]
fn map_writes_a_picture_and_figures_write_every_file_they_name() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    let run = |args: &[&str]| {
        common::graspmap(args);
    };
    run(&[
        "gen",
        "apple",
        "--points",
        "2000",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let m = dir.path().join("m");
    run(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "128",
        "--rolls",
        "2",
        "--backend",
        "cpu",
        "--cut",
        "--views",
        "0,0;90,30",
        "--ply",
        dir.path().join("m.ply").to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
    ]);
    assert!(m.join("map.png").exists() && dir.path().join("m.ply").exists());
    let png = image::open(m.join("map.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1024, 768));
    let r = dir.path().join("r.png");
    run(&[
        "render",
        m.to_str().unwrap(),
        "--measure",
        "fca",
        "--projection",
        "mollweide",
        "--size",
        "640,400",
        "--backend",
        "cpu",
        "--out",
        r.to_str().unwrap(),
    ]);
    assert_eq!(image::open(&r).unwrap().width(), 640);
    let quiet = dir.path().join("q");
    run(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "32",
        "--rolls",
        "1",
        "--no-render",
        "--out",
        quiet.to_str().unwrap(),
    ]);
    assert!(quiet.join("map.csv").exists() && !quiet.join("map.png").exists());
    let figs = dir.path().join("figs");
    run(&[
        "figures",
        "--points",
        "1500",
        "--directions",
        "128",
        "--rolls",
        "2",
        "--width",
        "320",
        "--backend",
        "cpu",
        "--out",
        figs.to_str().unwrap(),
    ]);
    let captions = std::fs::read_to_string(figs.join("captions.md")).unwrap();
    let named: Vec<&str> = captions
        .split('`')
        .filter(|s| s.ends_with(".png"))
        .collect();
    assert_eq!(named.len(), 6, "{captions}");
    for f in named {
        assert!(
            figs.join(f).exists(),
            "figures named {f} but did not write it"
        );
    }
}

/// A scan's sparse rows get discs as large as their spacing: a plane through the centre,
/// sampled every 1 mm on the left and every 3 mm on the right, shows the object's colour at
/// every pixel of its sparse half (discs sized for the dense half would leave the sphere
/// showing between them).
#[test]
fn point_discs_follow_the_local_spacing_so_sparse_rows_leave_no_holes() {
    let mut points = Vec::new();
    for (x0, x1, step) in [(-0.02f32, 0.0f32, 0.001f32), (0.0, 0.02, 0.003)] {
        let n = ((x1 - x0) / step).round() as i32;
        for i in 0..=n {
            for k in -((0.02 / step) as i32)..=((0.02 / step) as i32) {
                points.push(Vec3::new(x0 + i as f32 * step, 0.0, k as f32 * step));
            }
        }
    }
    let normals = vec![-Vec3::Y; points.len()];
    let scene = synthetic(|_| None, points, normals);
    let radii = &scene.radii;
    let (dense, sparse) = (radii[0], radii[radii.len() - 1]);
    assert!(sparse > 2.5 * dense, "{dense} {sparse}");
    let options = RenderOptions {
        cut: true,
        ..front(Projection::Sphere)
    };
    let p = render::render(&scene, &options, Backend::Cpu, None).unwrap();
    let r = p.views[0];
    // The sparse half spans x in (0, 0.02) m: pixels well inside it.
    let per_m = r.h as f32 / (2.0 * 0.05 * 1.12);
    let (cx, cy) = (r.x as f32 + r.w as f32 / 2.0, r.y as f32 + r.h as f32 / 2.0);
    let mut holes = 0;
    for px in (cx + 0.003 * per_m) as usize..(cx + 0.017 * per_m) as usize {
        for py in (cy - 0.015 * per_m) as usize..(cy + 0.015 * per_m) as usize {
            let c = p.pixel(px, py);
            if (c[0] as i32 - c[2] as i32) < 15 {
                holes += 1;
            }
        }
    }
    assert_eq!(holes, 0, "sphere pixels between the sparse discs");
}

#[test]
fn a_gripper_at_a_pose_is_drawn_as_the_wire_frame_of_its_boxes() {
    let bare = synthetic(|_| Some(1.0), vec![], vec![]);
    let mut with = bare.clone();
    let pose = graspmap::Pose {
        origin: Vec3::new(0.0, -0.04, 0.0),
        rotation: glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
    };
    let gripper = graspmap::Gripper::resolve("franka-hand").unwrap();
    with.hand = graspmap::render::scene::hand_at(&gripper, &pose);
    assert_eq!(with.hand.len(), 1 + 4 + 4, "palm, + and − finger boxes");
    let options = front(Projection::Sphere);
    let a = render::render(&bare, &options, Backend::Cpu, None).unwrap();
    let b = render::render(&with, &options, Backend::Cpu, None).unwrap();
    let r = b.views[0];
    let cam = graspmap::render::view::GpuView::new(
        with.com,
        with.radius,
        0.0,
        0.0,
        r.w as u32,
        r.h as u32,
        false,
        options.background,
    );
    let mut inked = 0;
    for corners in &with.hand {
        for c in corners {
            let (x, y, _) = cam.project(*c);
            if x < 1.0 || y < 1.0 || x >= r.w as f32 - 1.0 || y >= r.h as f32 - 1.0 {
                continue;
            }
            let (px, py) = (r.x + x as usize, r.y + y as usize);
            let near = |p: &graspmap::render::Picture| {
                (0..3)
                    .any(|dx| (0..3).any(|dy| luminance(p.pixel(px + dx - 1, py + dy - 1)) < 40.0))
            };
            assert!(!near(&a), "no ink without the gripper");
            inked += near(&b) as usize;
        }
    }
    assert!(inked >= 8, "{inked} corners drawn");
    // Everywhere else the picture is unchanged.
    let changed = a
        .rgba
        .chunks(4)
        .zip(b.rgba.chunks(4))
        .filter(|(x, y)| x != y)
        .count();
    assert!(
        changed > 100 && changed < a.rgba.len() / 4 / 10,
        "{changed}"
    );
}

#[test]
fn the_glb_holds_the_sphere_the_points_and_the_gripper_at_the_best_pose() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    let m = dir.path().join("m");
    let glb = dir.path().join("map.glb");
    for args in [
        vec![
            "-q",
            "gen",
            "apple",
            "--points",
            "2000",
            "--out",
            cloud.to_str().unwrap(),
        ],
        vec![
            "-q",
            "map",
            cloud.to_str().unwrap(),
            "--directions",
            "256",
            "--rolls",
            "4",
            "--no-render",
            "--out",
            m.to_str().unwrap(),
        ],
        vec![
            "-q",
            "render",
            m.to_str().unwrap(),
            "--glb",
            glb.to_str().unwrap(),
            "--out",
            dir.path().join("r.png").to_str().unwrap(),
        ],
    ] {
        common::graspmap(&args);
    }
    let (doc, data) = common::read_glb(&glb);
    let positions = |mesh: &str| common::glb_positions(&doc, &data, mesh);
    assert_eq!(positions("sphere").len(), 65 * 128);
    let loaded = graspmap::cloud::load(&cloud, &Default::default()).unwrap();
    assert_eq!(positions("points"), loaded.points);
    // The gripper: the map gripper's boxes at its best ok pose by q_fs, corner for corner.
    let table = graspmap::map::folder::MapTable::read(&m).unwrap();
    let best = graspmap::render::scene::pose_named(&table, "best", "q_fs").unwrap();
    let gripper: graspmap::Gripper = serde_json::from_value(table.json["gripper"].clone()).unwrap();
    let want: Vec<Vec3> = graspmap::render::scene::hand_at(&gripper, &table.poses[best])
        .into_iter()
        .flatten()
        .collect();
    let got = positions("gripper");
    assert_eq!(got.len(), 24);
    assert!(got.iter().zip(&want).all(|(a, b)| a.distance(*b) < 1e-6));
}

#[test]
fn a_map_folder_offers_theta_max_as_the_map_in_memory_does() {
    // `map --measure theta_max` draws from the registry; a folder has theta1 and theta2.
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    let (c, m) = (cloud.to_str().unwrap(), dir.path().join("m"));
    common::graspmap(&["-q", "gen", "apple", "--points", "2000", "--out", c]);
    common::graspmap(&[
        "-q",
        "map",
        c,
        "--directions",
        "128",
        "--rolls",
        "4",
        "--measure",
        "theta_max",
        "--out",
        m.to_str().unwrap(),
    ]);
    let redrawn = dir.path().join("r.png");
    common::graspmap(&[
        "-q",
        "render",
        m.to_str().unwrap(),
        "--measure",
        "theta_max",
        "--out",
        redrawn.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(m.join("map.png")).unwrap(),
        std::fs::read(&redrawn).unwrap(),
        "the folder's theta_max is the map's"
    );
}

/// The demo's kind of table scene (an apple, a box and a sphere) seen from (0.4, 0, 0.5),
/// and `plan VIEW --camera file` of it into `dir/NAME` with `extra` flags.
fn planned_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let scene = common::scene_file(dir, 0.0);
    common::scan_view(&scene, "0.4,0.0,0.5")
}

fn plan_into(view: &std::path::Path, out: &std::path::Path, extra: &[&str]) {
    common::cli(["-q", "plan"])
        .arg(view)
        .args(["--camera", "file", "--backend", "cpu", "--out"])
        .arg(out)
        .args(extra)
        .succeeds();
}

/// The share of pixels two equally sized pictures differ in.
fn differing(a: &std::path::Path, b: &std::path::Path) -> f64 {
    let (a, b) = (
        image::open(a).unwrap().to_rgb8(),
        image::open(b).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    let differ = a.pixels().zip(b.pixels()).filter(|(x, y)| x != y).count();
    differ as f64 / (a.width() * a.height()) as f64
}

#[test]
fn plan_draws_the_view_and_its_side_and_a_second_grasp_changes_a_few_pixels() {
    let dir = common::tempdir();
    let view = planned_scene(dir.path());
    let (one, two, none) = (
        dir.path().join("one"),
        dir.path().join("two"),
        dir.path().join("none"),
    );
    plan_into(&view, &one, &["--top", "1"]);
    plan_into(&view, &two, &["--top", "2"]);
    plan_into(&view, &none, &["--no-render"]);
    for name in ["plan.png", "plan_side.png"] {
        let (w, h) = image::image_dimensions(one.join(name)).unwrap();
        assert!(w >= 640 && h >= 480, "{name}: {w}×{h}");
        let share = differing(&one.join(name), &two.join(name));
        assert!(
            share > 0.0 && share < 0.1,
            "{name}: the second grasp changes {share}"
        );
        assert!(!none.join(name).exists(), "--no-render wrote {name}");
    }
    assert!(none.join("plan.csv").exists());
    // The front view is the camera's: the picture shows the table (grey) and each object in
    // its own colour; the grasps' boxes are coloured by p_hold (viridis, not grey).
    let front = image::open(one.join("plan.png")).unwrap().to_rgb8();
    let grey = front
        .pixels()
        .filter(|p| p[0] == p[1] && p[1] == p[2] && p[0] < 200)
        .count();
    assert!(grey > 10_000, "the table: {grey} grey pixels");
    // plan.json says where the view came from and how it was segmented.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("plan.json")).unwrap()).unwrap();
    assert_eq!(json["view"]["cloud"], view.display().to_string());
    assert_eq!(json["segment"]["method"], "plane");
    assert!(json["camera"][2].as_f64().unwrap() > 0.49);
}

#[test]
fn the_plan_glb_holds_the_points_and_each_grasp_at_its_pose() {
    let dir = common::tempdir();
    let view = planned_scene(dir.path());
    let out = dir.path().join("p");
    let glb = dir.path().join("plan.glb");
    plan_into(
        &view,
        &out,
        &["--no-render", "--glb", glb.to_str().unwrap()],
    );
    let (doc, data) = common::read_glb(&glb);
    let rows = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    let mut lines = rows.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let grasps: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    assert_eq!(grasps.len(), 5);
    let names: Vec<&str> = doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["points", "grasp_0", "grasp_1", "grasp_2", "grasp_3", "grasp_4"]
    );
    let loaded = graspmap::cloud::load(&view, &Default::default()).unwrap();
    assert_eq!(common::glb_positions(&doc, &data, "points"), loaded.points);
    let gripper = graspmap::Gripper::default();
    for (k, row) in grasps.iter().enumerate() {
        let node = &doc["nodes"][k + 1];
        let t: Vec<f64> = node["translation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let q: Vec<f64> = node["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (a, name) in t.iter().zip(["px", "py", "pz"]) {
            assert!((a - row[col(name)]).abs() < 1e-6, "grasp {k} {name}");
        }
        for (a, name) in q.iter().zip(["qx", "qy", "qz", "qw"]) {
            assert!((a - row[col(name)]).abs() < 1e-6, "grasp {k} {name}");
        }
        // Its mesh: the gripper's boxes in the gripper's frame, the fingers at its width.
        let want: Vec<Vec3> =
            graspmap::render::plan::hand_local(&gripper, row[col("width")] as f32)
                .into_iter()
                .flatten()
                .collect();
        let got = common::glb_positions(&doc, &data, &format!("grasp_{k}"));
        assert_eq!(got.len(), want.len());
        assert!(
            got.iter().zip(&want).all(|(a, b)| a.distance(*b) < 1e-6),
            "grasp {k}"
        );
        // The pads' inner faces lie the grasp's width apart.
        let inner = got[8..16].iter().map(|p| p.x).fold(f32::INFINITY, f32::min);
        assert!(
            (2.0 * inner - row[col("width")] as f32).abs() < 1e-5,
            "grasp {k}: {inner}"
        );
    }
    // A .glb into a folder that does not exist: refused before planning, nothing written.
    let missing = dir.path().join("missing").join("plan.glb");
    let refused = dir.path().join("refused");
    let err = common::cli(["plan"])
        .arg(&view)
        .args(["--camera", "file", "--backend", "cpu", "--glb"])
        .arg(&missing)
        .arg("--out")
        .arg(&refused)
        .fails();
    assert!(
        err.contains("--glb") && err.contains("does not exist"),
        "{err}"
    );
    assert!(!refused.exists() && !missing.exists());
}

#[test]
fn gpu_and_cpu_plan_pictures_agree() {
    if !common::gpu_or_skip("the GPU plan picture test") {
        return;
    }
    let dir = common::tempdir();
    let view = planned_scene(dir.path());
    let (cpu, gpu) = (dir.path().join("cpu"), dir.path().join("gpu"));
    plan_into(&view, &cpu, &[]);
    common::cli(["-q", "plan"])
        .arg(&view)
        .args(["--camera", "file", "--backend", "gpu", "--out"])
        .arg(&gpu)
        .succeeds();
    for name in ["plan.png", "plan_side.png"] {
        let share = differing(&cpu.join(name), &gpu.join(name));
        assert!(
            share < 0.005,
            "{name}: {:.3} % of pixels differ",
            100.0 * share
        );
    }
}

#[test]
fn view_draws_a_plan_folder_and_refuses_a_folder_that_is_neither() {
    let dir = common::tempdir();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let page = dir.path().join("page.html");
    let err = common::cli(["view"])
        .arg(&empty)
        .arg("--out")
        .arg(&page)
        .fails();
    assert!(
        err.contains("neither a map folder") && err.contains("plan folder"),
        "{err}"
    );
    assert!(!page.exists());
    let view = planned_scene(dir.path());
    let out = dir.path().join("p");
    plan_into(&view, &out, &["--no-render"]);
    common::cli(["-q", "view"])
        .arg(&out)
        .arg("--out")
        .arg(&page)
        .succeeds();
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("plan of view: 5 grasps on 3 objects"),
        "the page's title"
    );
    assert!(!html.contains("{{"), "every placeholder filled");
}

/// A colour's hue in degrees, and whether it has one (saturation above a tenth).
fn hue(c: [u8; 3]) -> Option<f32> {
    let [r, g, b] = c.map(|v| v as f32 / 255.0);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max <= 0.0 || (max - min) / max < 0.1 {
        return None;
    }
    let d = max - min;
    let h = if max == r {
        ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        (b - r) / d + 2.0
    } else {
        (r - g) / d + 4.0
    };
    Some(60.0 * h)
}

#[test]
fn the_demos_apple_picture_shows_its_map_over_the_whole_disc() {
    let dir = common::tempdir();
    let demo = dir.path().join("demo");
    common::cli([
        "-q",
        "demo",
        "--points",
        "5000",
        "--directions",
        "1024",
        "--rolls",
        "8",
    ])
    .args(["--backend", "cpu", "--out"])
    .arg(&demo)
    .succeeds();
    let png = image::open(demo.join("apple/map.png")).unwrap().to_rgb8();
    // The view (left of the colour bar, below the title): its non-white pixels are the disc.
    let (w, h) = png.dimensions();
    let disc: Vec<[u8; 3]> = (30..h)
        .flat_map(|y| (0..w - 120).map(move |x| (x, y)))
        .map(|(x, y)| png.get_pixel(x, y).0)
        .filter(|c| c.iter().map(|&v| v as u32).sum::<u32>() < 3 * 250)
        .collect();
    let mut hues: Vec<f32> = disc.iter().filter_map(|c| hue(*c)).collect();
    assert!(
        hues.len() * 2 >= disc.len(),
        "the map's colours cover {} of the disc's {} pixels",
        hues.len(),
        disc.len()
    );
    hues.sort_unstable_by(f32::total_cmp);
    let (lo, hi) = (hues[hues.len() / 20], hues[hues.len() * 19 / 20]);
    assert!(hi - lo >= 30.0, "the hues span {lo:.0}°–{hi:.0}°");
}
