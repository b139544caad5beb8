//! What a plan writes and draws: `plan.csv`, `plan.json` and the `.npy` poses, its
//! pictures (`plan.png`, `plan_side.png`), its `.glb`, and its interactive page.

use std::path::Path;

use glam::Vec3;

use super::{Plan, PlanOptions, PLAN_FIGURES};
use crate::cloud::Cloud;
use crate::error::{Error, Result};
use crate::poses::Pose;

/// Writes `plan.csv` (`best.csv`'s columns and `object`), `plan.json` (timings per stage,
/// objects, plane, the grasps) and `plan_graspnet.npy`/`plan_poses.npy` into `out`.
pub fn write_plan(
    plan: &Plan,
    options: &PlanOptions,
    gripper: &crate::Gripper,
    out: &Path,
) -> Result<()> {
    use crate::map::table::{Column, Table};
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let g = &plan.grasps;
    let frames: Vec<crate::poses::Frame> = g.iter().map(|x| x.pose.frame()).collect();
    let mut csv = Table::default();
    csv.push("rank", Column::Int((0..g.len() as i64).collect()));
    csv.push(
        "object",
        Column::Int(g.iter().map(|x| x.object as i64).collect()),
    );
    csv.push(
        "pose",
        Column::Int(g.iter().map(|x| x.index as i64).collect()),
    );
    let poses: Vec<Pose> = g.iter().map(|x| x.pose).collect();
    crate::workflows::best::push_pose_columns(&mut csv, &poses);
    let figure = |get: &dyn Fn(usize) -> f32| Column::Float((0..g.len()).map(get).collect());
    let reader = crate::map::measure_reader(&options.measure)?;
    csv.push("score", figure(&|i| g[i].score_value(reader)));
    for m in PLAN_FIGURES {
        let r = crate::map::figure_reader(m)?;
        csv.push(m, figure(&|i| r(&g[i].result)));
    }
    csv.push(
        "predicted",
        Column::Int(g.iter().map(|x| x.predicted as i64).collect()),
    );
    crate::base::files::write_atomic(&out.join("plan.csv"), csv.to_csv().as_bytes())?;
    let pad = gripper.pad();
    let mut graspnet = Vec::new();
    let mut matrices = Vec::new();
    for (x, f) in g.iter().zip(&frames) {
        let (row17, row16) = crate::workflows::best::exported(
            &x.pose,
            f,
            reader(&x.result),
            x.result.width,
            pad.z0 + pad.length,
            pad.width,
            x.object as f32,
        );
        graspnet.extend_from_slice(&row17);
        matrices.extend_from_slice(&row16);
    }
    crate::workflows::npy::write_f32(&out.join("plan_graspnet.npy"), &[g.len(), 17], &graspnet)?;
    crate::workflows::npy::write_f32(&out.join("plan_poses.npy"), &[g.len(), 4, 4], &matrices)?;
    let timings: serde_json::Map<String, serde_json::Value> = plan
        .timings
        .iter()
        .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
        .collect();
    let doc = serde_json::json!({
        "measure": options.measure,
        "top": options.top,
        "min_distance": options.min_distance,
        "clearance": options.clearance,
        "table_clearance": options.table_clearance,
        "support": options.support,
        "depth_scale": options.depth_scale,
        "coarse": [options.coarse.0, options.coarse.1],
        "rounds": options.rounds,
        "keep": options.keep,
        "timings_s": timings,
        "poses_scored": plan.objects.iter().map(|o| o.poses_scored).sum::<usize>(),
        "plane": plan.plane.map(|p| p.to_array()),
        "plane_points": plan.plane_points,
        "table_noise": plan.table_noise.0,
        "plane_band": plan.table_noise.1,
        "view": {
            "cloud": plan.view.0.display().to_string(),
            "units": crate::base::names::Named::name(plan.view.1.units),
            "sample": plan.view.1.sample,
            "seed": plan.view.1.seed,
        },
        "camera": plan.camera.map(|c| c.to_array()),
        "segment": {
            "method": crate::base::names::Named::name(options.segmentation),
            "plane_tolerance": options.segment.plane_tolerance,
            "cluster_tolerance": options.segment.cluster_tolerance,
            "min_cluster": options.segment.min_cluster,
            "seed": options.segment.seed,
        },
        "gripper": gripper,
        "objects": plan.objects,
        "note": plan.note,
        "grasps": g.iter().enumerate().map(|(rank, x)| serde_json::json!({
            "rank": rank, "object": x.object, "pose": x.index, "score": x.score_value(reader),
            "position": x.pose.origin.to_array(),
            "quaternion_xyzw": [x.pose.rotation.x, x.pose.rotation.y, x.pose.rotation.z, x.pose.rotation.w],
        })).collect::<Vec<_>>(),
    });
    crate::base::files::write_atomic(
        &out.join("plan.json"),
        serde_json::to_string_pretty(&doc).expect("json").as_bytes(),
    )
}

/// The grasps of `plan` as its pictures draw them: pose, width and `measure`'s value
/// (clamped to [0, 1], `mu_min` and `tau_g` as they are).
pub fn drawn_grasps(plan: &Plan, measure: &str) -> Result<Vec<crate::render::plan::DrawnGrasp>> {
    let reader = crate::map::measure_reader(measure)?;
    Ok(plan
        .grasps
        .iter()
        .map(|g| crate::render::plan::DrawnGrasp {
            pose: g.pose,
            width: g.result.width,
            value: reader(&g.result).clamp(0.0, 1.0),
        })
        .collect())
}

/// What `plan`'s pictures and `.glb` show of the view `cloud` it planned: its points by
/// segment and `grasps` ([`drawn_grasps`]) as `gripper`'s boxes.
pub fn plan_picture<'a>(
    plan: &'a Plan,
    cloud: &'a Cloud,
    gripper: &'a crate::Gripper,
    grasps: &'a [crate::render::plan::DrawnGrasp],
    measure: &'a str,
    title: &'a str,
) -> crate::render::plan::PlanPicture<'a> {
    crate::render::plan::PlanPicture {
        points: &cloud.points,
        normals: picture_normals(cloud, &plan.segments, plan.plane, &plan.object_normals),
        segments: &plan.segments,
        grasps,
        gripper,
        camera: plan.camera,
        up: plan.plane.map_or(Vec3::Z, |p| p.normal),
        measure,
        title,
    }
}

/// The normals a plan's pictures shade `cloud` with: its own, or while they are pending (a
/// view of points only, whose plan estimated only its objects'), the plane's normal on the
/// table's points (`segments` as [`point_segments`](super::point_segments) gives them),
/// the normals of `objects` (points and normals, as [`Plan::object_normals`]) on theirs, and
/// the others estimated.
fn picture_normals<'a>(
    cloud: &'a Cloud,
    segments: &[u32],
    plane: Option<crate::cloud::plane::Plane>,
    objects: &[(Vec<usize>, Vec<Vec3>)],
) -> std::borrow::Cow<'a, [Vec3]> {
    use crate::render::plan::TABLE;
    let Some(plane) = plane.filter(|_| cloud.pending_normals.is_some()) else {
        return cloud.all_normals();
    };
    let mut normals = vec![plane.normal; cloud.points.len()];
    let mut known: Vec<bool> = segments.iter().map(|&s| s == TABLE).collect();
    for (idx, seen) in objects {
        for (&i, &n) in idx.iter().zip(seen) {
            normals[i] = n;
            known[i] = true;
        }
    }
    let rest: Vec<usize> = (0..cloud.points.len()).filter(|&i| !known[i]).collect();
    for (i, n) in rest.iter().zip(cloud.normals_at(&rest)) {
        normals[*i] = n;
    }
    normals.into()
}

/// The size of `plan.png` and `plan_side.png`.
pub const PICTURE_SIZE: (u32, u32) = (1024, 768);

/// Writes `out/plan.png` (the view from its camera) and `out/plan_side.png` (from the side)
/// of `picture`, each drawn by `backend` (the GPU render pipeline or its CPU twin).
pub fn write_plan_pictures(
    picture: &crate::render::plan::PlanPicture<'_>,
    out: &Path,
    backend: crate::score::Backend,
    adapter: Option<&str>,
) -> Result<()> {
    let [front, side] = crate::render::plan::draw_plan(picture, PICTURE_SIZE, backend, adapter)?;
    front.save_png(&out.join("plan.png"))?;
    side.save_png(&out.join("plan_side.png"))
}

/// Writes the interactive page of the plan folder `dir` (its `plan.csv` and `plan.json`) to
/// `out`: the view `plan.json` names (or `cloud`), read and segmented again as the plan read
/// and segmented it, and each grasp of `plan.csv` at its pose.
pub fn write_plan_page(dir: &Path, cloud: Option<&Path>, out: &Path) -> Result<()> {
    use crate::base::names::Named;
    let json_path = dir.join("plan.json");
    let json = crate::map::folder::read_json(&json_path)?;
    let table = crate::map::table::Table::read_csv(&dir.join("plan.csv"))?;
    let bad = |key: &str, why: &str| Error::parse(&json_path, key, why.to_string());
    let view = &json["view"];
    if !view.is_object() {
        return Err(bad(
            "view",
            "missing: the plan was written by a graspmap without plan pages; plan the view again",
        ));
    }
    let path = match cloud {
        Some(c) => c.to_path_buf(),
        None => std::path::PathBuf::from(
            view["cloud"]
                .as_str()
                .ok_or_else(|| bad("view.cloud", "missing or not a string"))?,
        ),
    };
    let units = crate::cloud::Units::from_name(view["units"].as_str().unwrap_or("m"))
        .map_err(|m| bad("view.units", &m))?;
    let load = crate::cloud::LoadOptions {
        units,
        sample: view["sample"].as_u64().map(|n| n as usize),
        seed: view["seed"].as_u64().unwrap_or(0),
        defer_normals: true,
        ..Default::default()
    };
    let view_cloud = crate::cloud::load(&path, &load)?;
    let vec3 = |v: &serde_json::Value| -> Option<Vec3> {
        let a = v.as_array()?;
        let f = |k: usize| a.get(k)?.as_f64().map(|x| x as f32);
        Some(Vec3::new(f(0)?, f(1)?, f(2)?))
    };
    let camera = vec3(&json["camera"]);
    let segment = &json["segment"];
    let number = |key: &str| {
        segment[key]
            .as_f64()
            .ok_or_else(|| bad(&format!("segment.{key}"), "missing or not a number"))
    };
    let options = PlanOptions {
        segmentation: super::Segmentation::from_name(segment["method"].as_str().unwrap_or(""))
            .map_err(|m| bad("segment.method", &m))?,
        segment: crate::cloud::segment::SegmentOptions {
            plane_tolerance: number("plane_tolerance")? as f32,
            cluster_tolerance: number("cluster_tolerance")? as f32,
            min_cluster: number("min_cluster")? as usize,
            seed: number("seed")? as u64,
        },
        ..Default::default()
    };
    let segments = super::segment_view(&view_cloud, camera, &options, &path)?;
    let objects = json["objects"].as_array().map_or(0, Vec::len);
    if segments.objects.len() != objects {
        return Err(Error::invalid(
            "cloud",
            format!(
                "{} segments into {} objects where the plan found {objects}: is it the view the plan was made of?",
                path.display(),
                segments.objects.len()
            ),
        ));
    }
    let gripper: crate::Gripper = serde_json::from_value(json["gripper"].clone())
        .map_err(|e| bad("gripper", &e.to_string()))?;
    let measure = json["measure"].as_str().unwrap_or("p_hold").to_string();
    let csv = dir.join("plan.csv");
    let column = |name: &str| -> Result<Vec<f32>> {
        table
            .get(name)
            .and_then(|c| c.as_f32())
            .ok_or_else(|| Error::parse(&csv, "header", format!("no column {name}")))
    };
    let pose: Vec<Vec<f32>> = ["px", "py", "pz", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|c| column(c))
        .collect::<Result<_>>()?;
    let width = column("width")?;
    let value = column(&measure).or_else(|_| column("score"))?;
    let grasps: Vec<crate::render::plan::DrawnGrasp> = (0..table.rows())
        .map(|i| {
            let v: [f32; 7] = std::array::from_fn(|k| pose[k][i]);
            let (pose, _) = crate::poses::pose_from_values(v)
                .map_err(|m| Error::parse(&csv, format!("row {}", i + 2), m))?;
            Ok(crate::render::plan::DrawnGrasp {
                pose,
                width: width[i],
                value: value[i].clamp(0.0, 1.0),
            })
        })
        .collect::<Result<_>>()?;
    let labels = super::point_segments(&segments, view_cloud.points.len());
    let up = json["plane"]
        .as_array()
        .and_then(|_| vec3(&json["plane"]))
        .unwrap_or(Vec3::Z);
    let title = format!(
        "plan of {}: {} grasps on {objects} objects, by {measure}",
        crate::render::picture::object_name(&path),
        grasps.len()
    );
    let picture = crate::render::plan::PlanPicture {
        points: &view_cloud.points,
        normals: picture_normals(&view_cloud, &labels, segments.plane, &[]),
        segments: &labels,
        grasps: &grasps,
        gripper: &gripper,
        camera,
        up,
        measure: &measure,
        title: &title,
    };
    crate::render::plan_page::write_plan_page(
        out,
        &crate::render::plan_page::PlanPage {
            picture: &picture,
            table: &table,
            source: dir,
        },
    )
}
