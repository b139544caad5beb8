//! Completion of a single view on a support plane (SPEC §10, `--complete`): fitted boxes and
//! cylinders against the shapes they were scanned from, `auto`'s choice, the safety of the
//! completed maps against the whole object, the `predicted` column against a brute-force
//! nearest point, the completed cloud, `plan`'s default and the bad inputs.

mod common;

use std::path::Path;

use glam::Vec3;
use graspmap::cloud::generate::{mesh, Shape};
use graspmap::cloud::plane::Plane;
use graspmap::cloud::scan::{scan_mesh, DepthNoise, ScanCamera};
use graspmap::cloud::{from_raw, Cloud, LoadOptions, RawCloud};
use graspmap::map::pipeline::CameraSource;
use graspmap::score::score_cpu;
use graspmap::views::complete::{complete, Completion, Input};
use graspmap::{Directions, Inputs, Status};

/// A triangle mesh: vertices and faces.
type Mesh = (Vec<Vec3>, Vec<[u32; 3]>);

/// A closed upright cylinder of `radius` and `height` standing on z = 0.
fn cylinder_mesh(radius: f32, height: f32) -> Mesh {
    elliptic_cylinder_mesh(radius, radius, height)
}

/// A closed upright cylinder of elliptic section (half axes `rx` along x, `ry` along y) and
/// `height`, standing on z = 0.
fn elliptic_cylinder_mesh(rx: f32, ry: f32, height: f32) -> Mesh {
    let n = 96u32;
    let mut v = vec![Vec3::ZERO, Vec3::new(0.0, 0.0, height)];
    for i in 0..n {
        let a = std::f32::consts::TAU * i as f32 / n as f32;
        let (x, y) = (rx * a.cos(), ry * a.sin());
        v.push(Vec3::new(x, y, 0.0));
        v.push(Vec3::new(x, y, height));
    }
    let mut f = Vec::new();
    for i in 0..n {
        let (b0, t0) = (2 + 2 * i, 3 + 2 * i);
        let (b1, t1) = (2 + 2 * ((i + 1) % n), 3 + 2 * ((i + 1) % n));
        f.push([0, b1, b0]);
        f.push([1, t0, t1]);
        f.push([b0, b1, t1]);
        f.push([b0, t1, t0]);
    }
    (v, f)
}

/// The box of the generated shapes, 60 × 40 × 100 mm, moved to stand on z = 0.
fn box_mesh() -> Mesh {
    let (v, f) = mesh(Shape::Box(Vec3::new(0.06, 0.04, 0.1)));
    (
        v.into_iter()
            .map(|p| p + Vec3::new(0.0, 0.0, 0.05))
            .collect(),
        f,
    )
}

/// The mesh's view from `camera` (looking at its middle) as a cloud.
fn view(mesh: &Mesh, camera: Vec3, look_at: Vec3) -> Cloud {
    scanned(mesh, &ScanCamera::new(camera, look_at))
}

/// The mesh's view by a scan camera as a cloud.
fn scanned(mesh: &Mesh, camera: &ScanCamera) -> Cloud {
    let (p, n) = scan_mesh(&mesh.0, &mesh.1, camera).unwrap();
    from_raw(
        Path::new("view"),
        RawCloud {
            positions: p,
            normals: Some(n),
            faces: Vec::new(),
            colors: None,
            viewpoint: Some(camera.position),
            labels: None,
        },
        &LoadOptions::default(),
    )
    .unwrap()
}

fn table() -> Plane {
    Plane::new(Vec3::Z, 0.0).unwrap()
}

/// `method`'s completion of a view from `camera` on the table (margin 2 mm).
fn completed(method: Completion, v: &Cloud, camera: Vec3) -> graspmap::views::complete::Completed {
    let plane = table();
    complete(
        method,
        &Input {
            points: &v.points,
            normals: &v.normals,
            plane: Some(&plane),
            cameras: &[camera],
            margin: 0.002,
        },
    )
    .unwrap()
}

/// `auto`'s completion of a view from `camera` on the table (margin 2 mm).
fn auto(v: &Cloud, camera: Vec3) -> graspmap::views::complete::Completed {
    completed(Completion::Auto, v, camera)
}

fn inputs(camera: Vec3, complete: Option<Completion>) -> Inputs {
    let mut i = Inputs::new("view");
    i.backend = graspmap::Backend::Cpu;
    i.cameras = vec![CameraSource::At(camera)];
    i.plane = Some(table());
    i.complete = complete;
    i
}

/// The distance from `p` to the surface of the mesh (its triangles, brute force).
fn to_mesh(mesh: &Mesh, p: Vec3) -> f32 {
    mesh.1
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.0[i as usize]);
            closest_on_triangle(p, a, b, c).distance(p)
        })
        .fold(f32::INFINITY, f32::min)
}

/// The point of triangle `abc` nearest to `p` (Ericson, Real-Time Collision Detection 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[test]
fn a_box_and_a_cylinder_are_recovered_from_one_view() {
    for (name, shape, camera, want) in [
        (
            "box",
            box_mesh(),
            Vec3::new(0.4, 0.25, 0.35),
            Completion::Box,
        ),
        (
            "cylinder",
            cylinder_mesh(0.033, 0.12),
            Vec3::new(-0.3, 0.4, 0.35),
            Completion::Cylinder,
        ),
    ] {
        let look = Vec3::new(0.0, 0.0, 0.05);
        let v = view(&shape, camera, look);
        let done = auto(&v, camera);
        assert_eq!(done.method, want, "{name}: {:?}", done.candidates);
        assert!(!done.points.is_empty(), "{name}");
        if name == "box" {
            // One virtual camera per side the real one did not see (two, from this corner),
            // each facing its side square: level with the real camera, along the side's
            // normal (the box's sides are along x and y), as far out.
            let centre = Vec3::new(0.0, 0.0, 0.05);
            let (rise, level) = (camera.z - centre.z, (camera - centre).truncate().length());
            assert_eq!(done.cameras.len(), 2, "{:?}", done.cameras);
            for c in &done.cameras {
                let d = *c - centre;
                assert!((d.z - rise).abs() < 0.005, "{c:?}");
                assert!((d.truncate().length() - level).abs() < 0.005, "{c:?}");
                assert!(
                    d.x.abs().min(d.y.abs()) < 0.005,
                    "{c:?}: not along a side's normal"
                );
                assert!(d.x < 0.005 || d.y < 0.005, "{c:?}: a side the camera saw");
            }
        } else {
            assert_eq!(done.cameras.len(), 1, "{name}");
        }
        // The fit's sizes are the shape's.
        let fit = done
            .candidates
            .iter()
            .find(|c| c.accepted && c.method == name)
            .unwrap();
        let size = &fit.parameters["size"];
        let expected: &[f32] = if name == "box" {
            &[0.06, 0.04, 0.1]
        } else {
            &[0.033, 0.12]
        };
        let mut got = size.clone();
        let mut exp = expected.to_vec();
        if name == "box" {
            got[..2].sort_by(f32::total_cmp);
            exp[..2].sort_by(f32::total_cmp);
        }
        for (g, e) in got.iter().zip(&exp) {
            assert!((g - e).abs() < 0.003, "{name}: size {got:?} vs {exp:?}");
        }
        // Every predicted point lies on the unseen side, at most the inflation (and the
        // sampling's rounding) outside the true surface, and none inside it by more than 2 mm.
        let inflate = graspmap::views::complete::INFLATE
            .max(2.0 * graspmap::cloud::median_spacing(&v.points));
        let seen: Vec<Vec3> = v.points.clone();
        for p in done.points.iter().step_by(7) {
            let d = to_mesh(&shape, *p);
            assert!(
                d < inflate + 0.002,
                "{name}: {p} lies {d} m from the surface"
            );
            let nearest_seen = seen
                .iter()
                .map(|q| q.distance(*p))
                .fold(f32::INFINITY, f32::min);
            assert!(nearest_seen > 0.002, "{name}: {p} repeats a seen point");
        }
    }
}

/// Kinect depth noise scatters a seen face's points (and the top's edge) outward, and the
/// shadow's outline follows the farthest of them: fitted on the outline alone, one side of
/// this box came out 4.4–6.3 mm too wide from each of these cameras. Its sides leave the
/// outermost few points out, so that each side is off by less than the inflation the unseen
/// side is grown by (3 mm), whichever way: a box 3 mm too wide leaves no room for a 100 mm
/// jaw across an 89 mm box.
#[test]
fn kinect_noise_does_not_widen_the_box() {
    let shape = box_mesh();
    let look = Vec3::new(0.0, 0.0, 0.05);
    for (k, camera) in [
        Vec3::new(0.45, 0.2, 0.32),
        Vec3::new(-0.3, 0.42, 0.32),
        Vec3::new(0.1, -0.48, 0.32),
    ]
    .into_iter()
    .enumerate()
    {
        let cam = ScanCamera {
            noise: DepthNoise::Kinect,
            seed: k as u64,
            ..ScanCamera::new(camera, look)
        };
        let done = completed(Completion::Box, &scanned(&shape, &cam), camera);
        let mut got = done.candidates[0].parameters["size"][..2].to_vec();
        got.sort_by(f32::total_cmp);
        for (g, e) in got.iter().zip([0.04, 0.06]) {
            assert!(
                (g - e).abs() < graspmap::views::complete::INFLATE,
                "camera {k}: side {g} m for {e} m"
            );
        }
    }
}

/// An oval tin (an upright cylinder of elliptic section, 90 × 50 × 80 mm) is neither box nor
/// cylinder; its top, seen whole, casts its footprint, and `auto` completes it as the prism
/// whose outline is that ellipse, the unseen back included.
#[test]
fn an_oval_tin_is_completed_as_a_prism() {
    let (rx, ry, height) = (0.045, 0.025, 0.08);
    let tin = elliptic_cylinder_mesh(rx, ry, height);
    let camera = Vec3::new(0.35, 0.3, 0.35);
    let v = view(&tin, camera, Vec3::new(0.0, 0.0, 0.04));
    let done = auto(&v, camera);
    assert_eq!(done.method, Completion::Prism, "{:?}", done.candidates);
    let fit = done
        .candidates
        .iter()
        .find(|c| c.method == "prism")
        .unwrap();
    assert!(
        (fit.parameters["size"][0] - height).abs() < 0.003,
        "{fit:?}"
    );
    // The outline's corners lie on the ellipse (the distance along its normal, to first
    // order: (|q|_e − 1) / |∇|q|_e|), the far half included.
    let outline = &fit.parameters["outline"];
    let mut far = 0usize;
    for c in outline.chunks(3) {
        let (x, y) = (c[0], c[1]);
        let e = ((x / rx).powi(2) + (y / ry).powi(2)).sqrt();
        let grad = ((x / (rx * rx)).powi(2) + (y / (ry * ry)).powi(2)).sqrt() / e.max(1e-6);
        let off = (e - 1.0) / grad;
        assert!(
            off.abs() < 0.002,
            "corner ({x}, {y}) lies {off} m off the ellipse"
        );
        assert!(
            c[2].abs() < 1e-4,
            "corner ({x}, {y}) off the table: {}",
            c[2]
        );
        far += (Vec3::new(x, y, 0.0).dot(camera.truncate().extend(0.0)) < 0.0) as usize;
    }
    assert!(
        far >= 3,
        "the outline has {far} corners on the far side: {outline:?}"
    );
    // Every predicted point lies within the inflation (and 2 mm of the sampling's rounding)
    // of the tin's surface and repeats no seen point; some lie on the far side.
    let inflate =
        graspmap::views::complete::INFLATE.max(2.0 * graspmap::cloud::median_spacing(&v.points));
    assert!(!done.points.is_empty());
    for p in done.points.iter().step_by(5) {
        let d = to_mesh(&tin, *p);
        assert!(d < inflate + 0.002, "{p} lies {d} m from the surface");
        let nearest_seen = v
            .points
            .iter()
            .map(|q| q.distance(*p))
            .fold(f32::INFINITY, f32::min);
        assert!(nearest_seen > 0.002, "{p} repeats a seen point");
    }
    let toward = camera.truncate().normalize();
    assert!(done
        .points
        .iter()
        .any(|p| p.truncate().dot(toward) < -0.015));
    assert!(!done.cameras.is_empty());
}

/// A closed frustum standing on z = 0: radius `bottom` at the table, `top` at `height`.
fn frustum_mesh(bottom: f32, top: f32, height: f32) -> Mesh {
    let (mut v, f) = cylinder_mesh(1.0, height);
    for p in &mut v {
        let r = if p.z > 0.0 { top } else { bottom };
        (p.x, p.y) = (p.x * r, p.y * r);
    }
    (v, f)
}

/// A tapering bottle (a frustum 80 mm across at the table, 40 mm at its 100 mm top) is no
/// prism: its shadow is the wide base, and the extrusion of it up to the top lies far from
/// the seen sides, so `auto` refuses it on its residual.
#[test]
fn a_tapering_bottle_is_no_prism() {
    let bottle = frustum_mesh(0.04, 0.02, 0.1);
    let camera = Vec3::new(0.35, 0.3, 0.35);
    let v = view(&bottle, camera, Vec3::new(0.0, 0.0, 0.05));
    let done = auto(&v, camera);
    assert_ne!(done.method, Completion::Prism, "{:?}", done.candidates);
    let prism = done
        .candidates
        .iter()
        .find(|c| c.method == "prism")
        .expect("auto tries the prism when neither box nor cylinder fits");
    assert!(
        !prism.accepted && prism.residual > 0.004,
        "the extrusion of the base lies far from the sides: {prism:?}"
    );
}

#[test]
fn auto_takes_no_primitive_for_an_apple_and_nothing_without_a_plane() {
    let (v, f) = mesh(Shape::Apple);
    let low = v.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
    let apple = (
        v.into_iter().map(|p| p - Vec3::Z * low).collect::<Vec<_>>(),
        f,
    );
    let camera = Vec3::new(0.45, 0.1, 0.35);
    let c = view(&apple, camera, Vec3::new(0.0, 0.0, 0.035));
    let plane = table();
    let input = Input {
        points: &c.points,
        normals: &c.normals,
        plane: Some(&plane),
        cameras: &[camera],
        margin: 0.002,
    };
    let done = complete(Completion::Auto, &input).unwrap();
    assert!(
        !matches!(done.method, Completion::Box),
        "an apple is no box: {:?}",
        done.candidates
    );
    let none = complete(
        Completion::Auto,
        &Input {
            plane: None,
            ..input
        },
    )
    .unwrap();
    assert!(none.points.is_empty() && none.method == Completion::None && none.note.is_some());
    let err = complete(
        Completion::Box,
        &Input {
            plane: None,
            ..input
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("complete") && err.contains("plane"), "{err}");
}

/// A symmetry needs the seen side to overlap its own mirror image. The YCB bleach bottle,
/// standing as the pick benchmark settles it and seen by that benchmark's camera 0, is no
/// mirror image of itself front to back: the nearest plane the camera does not contradict
/// mirrors its seen side well short of its back, and little of that mirror image lands on
/// seen points, so `auto` does not take it. A sphere's mirror image lands on its seen cap
/// and side, and `auto` takes it.
#[test]
fn a_symmetry_needs_the_seen_side_to_overlap_its_mirror_image() {
    use graspmap::views::complete::MIN_SYMMETRY_SUPPORT;
    let support = |c: &graspmap::views::complete::Completed| {
        let s = c.candidates.iter().find(|c| c.method == "symmetry");
        s.map(|s| {
            (
                s.parameters["support"][0],
                s.accepted,
                s.parameters["normal"].clone(),
            )
        })
    };
    if let Some(path) = common::ycb("021_bleach_cleanser.ply") {
        let ((v, f), _) = graspmap::cloud::load_mesh(&path, graspmap::cloud::Units::M).unwrap();
        let bottle: Mesh = (
            v.into_iter()
                .map(|p| p + Vec3::new(0.017, -0.0116, 0.0004))
                .collect(),
            f,
        );
        let (lo, hi) = bottle
            .0
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &p| {
                (a.min(p), b.max(p))
            });
        let camera = Vec3::new(0.2858, 0.3484, 0.4155);
        let v = view(&bottle, camera, (lo + hi) / 2.0);
        let forced = completed(Completion::Symmetry, &v, camera);
        let (share, accepted, normal) = support(&forced).expect("a plane is found");
        // The mirror image's far side against the bottle's back, along the plane's normal.
        let h = Vec3::new(normal[0], normal[1], normal[2]);
        let near = v
            .points
            .iter()
            .map(|p| p.dot(h))
            .fold(f32::INFINITY, f32::min);
        let mirrored_far = -2.0 * normal[3] - near;
        let back = bottle
            .0
            .iter()
            .map(|p| p.dot(h))
            .fold(f32::NEG_INFINITY, f32::max);
        eprintln!(
            "bleach bottle: support {share:.3}, back {:.1} mm beyond the mirror image",
            1e3 * (back - mirrored_far)
        );
        assert!(
            back - mirrored_far > 0.01,
            "the mirror image reaches the back"
        );
        assert!(share < MIN_SYMMETRY_SUPPORT && !accepted, "support {share}");
        assert_ne!(auto(&v, camera).method, Completion::Symmetry);
    }
    let (v, f) = mesh(Shape::Sphere(0.04));
    let ball: Mesh = (v.into_iter().map(|p| p + Vec3::Z * 0.04).collect(), f);
    let camera = Vec3::new(0.45, 0.1, 0.35);
    let v = view(&ball, camera, Vec3::new(0.0, 0.0, 0.04));
    let done = auto(&v, camera);
    let (share, accepted, _) = support(&done).expect("symmetry is tried");
    eprintln!("sphere: support {share:.3}");
    assert!(share >= MIN_SYMMETRY_SUPPORT && accepted, "support {share}");
    assert_eq!(done.method, Completion::Symmetry, "{:?}", done.candidates);
}

/// The completed view's map against the whole object (sampled to 20 000 points): the
/// view's `ok` poses that collide with it, and how many `ok` poses there are.
fn against_whole(
    shape: &Mesh,
    camera: Vec3,
    complete: Option<Completion>,
) -> (usize, usize, graspmap::GraspMap, graspmap::Prepared) {
    let v = view(shape, camera, Vec3::new(0.0, 0.0, 0.05));
    let prepared = graspmap::map::pipeline::prepare_cloud(&inputs(camera, complete), v).unwrap();
    let map = prepared
        .map_auto(Directions::Fibonacci(512), 8, 0.005, &|_| {})
        .unwrap();
    let dir = common::tempdir();
    let mesh_path = dir.path().join("whole.ply");
    std::fs::write(
        &mesh_path,
        graspmap::cloud::encode_mesh(&shape.0, None, &shape.1),
    )
    .unwrap();
    let mut whole = Inputs::new(&mesh_path);
    whole.load.sample = Some(20_000);
    whole.plane = Some(table());
    let whole = graspmap::prepare(&whole).unwrap();
    let statuses: Vec<Status> =
        score_cpu(&whole.scene, &whole.params, &map.poses.poses, None, &|_| {})
            .into_iter()
            .map(|r| r.status)
            .collect();
    let ok = map
        .results
        .iter()
        .filter(|r| r.status == Status::Ok)
        .count();
    let false_ok = map
        .results
        .iter()
        .zip(&statuses)
        .filter(|(r, s)| r.status == Status::Ok && **s == Status::Collision)
        .count();
    (ok, false_ok, map, prepared)
}

/// The box and the upright cylinder, each with the camera that sees it (the completed views'
/// tests).
fn standing_shapes() -> [(&'static str, Mesh, Vec3); 2] {
    [
        ("box", box_mesh(), Vec3::new(0.4, 0.25, 0.35)),
        (
            "cylinder",
            cylinder_mesh(0.033, 0.12),
            Vec3::new(-0.3, 0.4, 0.35),
        ),
    ]
}

#[test]
fn completed_views_are_safe_and_keep_more_grasps() {
    for (name, shape, camera) in standing_shapes() {
        let (ok_none, false_none, _, _) = against_whole(&shape, camera, None);
        let (ok, false_ok, map, prepared) = against_whole(&shape, camera, Some(Completion::Auto));
        eprintln!("{name}: ok {ok_none} -> {ok}, false-ok {false_none} -> {false_ok}");
        assert!(
            (false_ok as f64) <= 0.01 * ok as f64,
            "{name}: {false_ok} of {ok} ok poses collide with the whole object"
        );
        assert!(
            ok as f64 >= 1.2 * ok_none as f64,
            "{name}: completion keeps {ok} ok poses, the camera alone {ok_none}"
        );
        // `predicted` against a brute-force nearest point.
        let flags = map.predicted.as_ref().expect("a predicted column");
        let points = &prepared.cloud.points;
        // The distances from a contact to the nearest observed and predicted point.
        let nearest = |q: Vec3| {
            let d = |r: std::ops::Range<usize>| {
                r.map(|i| points[i].distance(q))
                    .fold(f32::INFINITY, f32::min)
            };
            (
                d(0..prepared.observed_points),
                d(prepared.observed_points..points.len()),
            )
        };
        let mut on_predicted = 0;
        for (r, &flag) in map.results.iter().zip(flags).step_by(3) {
            let (near1, near2) = (nearest(r.p1), nearest(r.p2));
            // A contact as near to a predicted point as to a seen one may be either.
            let tie = |(seen, predicted): (f32, f32)| (seen - predicted).abs() < 1e-6;
            if r.status == Status::Ok && (tie(near1) || tie(near2)) {
                continue;
            }
            let want = r.status == Status::Ok && (near1.1 < near1.0 || near2.1 < near2.0);
            assert_eq!(flag, want, "{name}: contacts {} {}", r.p1, r.p2);
            on_predicted += want as usize;
        }
        assert!(
            on_predicted > 0,
            "{name}: some grasps hold the predicted side"
        );
        let csv = map.to_csv();
        assert!(csv.lines().next().unwrap().ends_with(",predicted"));
        assert!(map.to_json()["completion"]["candidates"].is_array());
    }
}

#[test]
fn maps_without_completion_have_no_predicted_column_and_the_completed_cloud_is_labelled() {
    let shape = box_mesh();
    let camera = Vec3::new(0.4, 0.25, 0.35);
    let (_, _, map, _) = against_whole(&shape, camera, None);
    assert!(map.predicted.is_none() && !map.to_csv().lines().next().unwrap().contains("predicted"));
    let v = view(&shape, camera, Vec3::new(0.0, 0.0, 0.05));
    let seen = v.points.len();
    let prepared =
        graspmap::map::pipeline::prepare_cloud(&inputs(camera, Some(Completion::Box)), v).unwrap();
    let dir = common::tempdir();
    let path = dir.path().join("completed.ply");
    prepared.write_completed(&path).unwrap();
    let back = graspmap::cloud::read_raw(&path).unwrap();
    let labels = back.labels.unwrap();
    assert_eq!(labels.len(), prepared.cloud.points.len());
    assert!(labels[..seen].iter().all(|&l| l == 0) && labels[seen..].iter().all(|&l| l == 1));
    assert!(labels.len() > seen);
    let err = prepared
        .write_completed(&dir.path().join("c.xyz"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("completed_out"), "{err}");
}

#[test]
fn bad_completion_inputs_are_refused() {
    let shape = box_mesh();
    let camera = Vec3::new(0.4, 0.25, 0.35);
    let v = view(&shape, camera, Vec3::new(0.0, 0.0, 0.05));
    // A negative margin, with or without a camera.
    for cameras in [vec![], vec![CameraSource::At(camera)]] {
        let mut i = inputs(camera, None);
        i.cameras = cameras;
        i.occlusion_margin = -0.001;
        let err = graspmap::map::pipeline::prepare_cloud(&i, v.clone())
            .unwrap_err()
            .to_string();
        assert!(err.contains("occlusion_margin"), "{err}");
    }
    // A fitted completion without its camera or plane.
    let mut i = inputs(camera, Some(Completion::Cylinder));
    i.cameras.clear();
    let err = graspmap::map::pipeline::prepare_cloud(&i, v.clone())
        .unwrap_err()
        .to_string();
    assert!(err.contains("complete") && err.contains("camera"), "{err}");
    let mut i = inputs(camera, Some(Completion::Symmetry));
    i.plane = None;
    let err = graspmap::map::pipeline::prepare_cloud(&i, v.clone())
        .unwrap_err()
        .to_string();
    assert!(err.contains("plane"), "{err}");
    // The option's text: the library's message for the CLI and Python alike.
    let mut s = graspmap::options::Settings::new("view");
    let err = s.set("complete", "sphere").unwrap_err().to_string();
    assert!(err.contains("complete") && err.contains("auto"), "{err}");
    let mut s = graspmap::options::Settings::new("view");
    s.set("occlusion_margin", "-0.5").unwrap();
    let err = graspmap::map::pipeline::prepare_cloud(&s.inputs(), v)
        .unwrap_err()
        .to_string();
    assert!(err.contains("occlusion_margin"), "{err}");
}

#[test]
fn plan_completes_by_default_on_a_table() {
    let dir = common::tempdir();
    let shape = box_mesh();
    let mesh_path = dir.path().join("box.ply");
    std::fs::write(
        &mesh_path,
        graspmap::cloud::encode_mesh(&shape.0, None, &shape.1),
    )
    .unwrap();
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(
        &scene_path,
        format!(
            "[table]\nheight = 0.0\nsize = [0.6, 0.6]\n[[object]]\nmesh = {:?}\nposition = [0.0, 0.0, 0.0]\nrpy = [0, 0, 25]\n",
            mesh_path.display().to_string()
        ),
    )
    .unwrap();
    let (vertices, faces, labels) = graspmap::cloud::scan::load_scene(&scene_path).unwrap();
    let camera = Vec3::new(0.45, 0.0, 0.32);
    let (points, normals, _) = graspmap::cloud::scan::scan_mesh_labelled(
        &vertices,
        &faces,
        &labels,
        &ScanCamera::new(camera, Vec3::new(0.0, 0.0, 0.05)),
    )
    .unwrap();
    let cloud = from_raw(
        Path::new("scene"),
        RawCloud {
            positions: points,
            normals: Some(normals),
            faces: Vec::new(),
            colors: None,
            viewpoint: Some(camera),
            labels: None,
        },
        &LoadOptions::default(),
    )
    .unwrap();
    let options = graspmap::workflows::plan::PlanOptions::default();
    let mut scorer = graspmap::score::Scorer::new(graspmap::Backend::Cpu, None).unwrap();
    let mut i = Inputs::new("scene");
    i.backend = graspmap::Backend::Cpu;
    i.cameras = vec![CameraSource::File];
    let p = graspmap::workflows::plan::plan(&i, &cloud, &options, &mut scorer).unwrap();
    assert_eq!(p.objects.len(), 1);
    assert_eq!(p.objects[0].complete, "box", "{:?}", p.objects);
    assert!(p.objects[0].predicted_points > 0 && !p.grasps.is_empty());
    // plan.json says what was tried: the method used is the accepted candidate that lies
    // nearest the points, and an accepted one carries no note.
    let tried = &p.objects[0].complete_candidates;
    let taken: Vec<_> = tried.iter().filter(|c| c.accepted).collect();
    let best = taken
        .iter()
        .min_by(|a, b| a.residual.total_cmp(&b.residual))
        .expect("an accepted candidate");
    assert_eq!(best.method, "box", "{tried:?}");
    assert!(taken.iter().all(|c| c.note.is_none()));
    assert!(tried
        .iter()
        .filter(|c| !c.accepted)
        .all(|c| c.note.is_some()));
    assert!(p.objects[0].complete_note.is_none());
    i.complete = Some(Completion::None);
    let q = graspmap::workflows::plan::plan(&i, &cloud, &options, &mut scorer).unwrap();
    assert_eq!(q.objects[0].complete, "none");
    assert_eq!(q.objects[0].predicted_points, 0);
    assert!(q.objects[0].complete_candidates.is_empty());
    assert!(q.grasps.iter().all(|g| !g.predicted));
    // Completion finds grasps across the unseen side: more ok poses than the camera alone.
    assert!(
        p.objects[0].ok > q.objects[0].ok,
        "{} vs {}",
        p.objects[0].ok,
        q.objects[0].ok
    );
}

/// `plan`'s early verdict (`certainly_not_ok`) against the scorer, pose by pose, on views with
/// one camera (no completion) and with several (a completed box's facing cameras, a
/// cylinder's turned one), for a map's poses and each 3 cm deeper: what it drops is not `ok`
/// as the scorer says it, and what it lets through is never `occluded` (not strict, it
/// decides occlusion whole). With several cameras, some poses are found colliding by the
/// walk (the same scene without its table).
#[test]
fn plans_early_verdict_agrees_with_the_scorer() {
    use graspmap::score::cpu::{certainly_not_ok, score_pose};
    for (name, shape, camera) in standing_shapes() {
        for complete in [None, Some(Completion::Auto)] {
            let v = view(&shape, camera, Vec3::new(0.0, 0.0, 0.05));
            let prepared =
                graspmap::map::pipeline::prepare_cloud(&inputs(camera, complete), v).unwrap();
            let (scene, params) = (&prepared.scene, &prepared.params);
            let cameras = scene.views.cameras.len();
            assert_eq!(cameras > 1, complete.is_some(), "{name}: {cameras} cameras");
            let mut tableless = scene.clone();
            tableless.plane = None;
            // The map's poses, and each pushed 3 cm on along its approach (into the object).
            let mut poses = prepared
                .map_auto(Directions::Fibonacci(256), 8, 0.01, &|_| {})
                .unwrap()
                .poses
                .poses;
            let deeper: Vec<graspmap::Pose> = poses
                .iter()
                .map(|p| graspmap::Pose {
                    origin: p.origin + 0.03 * p.frame().a,
                    ..*p
                })
                .collect();
            poses.extend(deeper);
            let (mut collide, mut occluded, mut through, mut walked) = (0, 0, 0, 0);
            for pose in &poses {
                let frame = pose.frame();
                let late = score_pose(scene, params, &frame).status;
                match certainly_not_ok(scene, &scene.views, params, &frame) {
                    Some(Status::Collision) => {
                        assert_eq!(late, Status::Collision, "{name}: {pose:?}");
                        collide += 1;
                    }
                    Some(status) => {
                        assert_eq!(status, Status::Occluded, "{name}");
                        assert!(
                            matches!(late, Status::Occluded | Status::Collision),
                            "{name}: {late:?}"
                        );
                        occluded += 1;
                    }
                    None => {
                        assert_ne!(late, Status::Occluded, "{name}: {pose:?}");
                        through += 1;
                    }
                }
                walked += (certainly_not_ok(&tableless, &scene.views, params, &frame)
                    == Some(Status::Collision)) as usize;
            }
            eprintln!(
                "{name} {complete:?}: {collide} collide ({walked} without the table), {occluded} occluded, {through} scored"
            );
            assert!(collide > 0 && through > 0, "{name}");
            if cameras > 1 {
                assert!(walked > 0, "{name}: no pose was walked");
            } else {
                assert!(occluded > 0 && walked == 0, "{name}: {occluded} {walked}");
            }
        }
    }
}
