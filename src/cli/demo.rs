//! `graspmap demo`: the README's first command — maps of the generated apple and cube, a
//! single view, and a table scene planned.

use std::path::PathBuf;

use clap::Args;
use graspmap::cloud::generate::{write_generated, Shape};
use graspmap::{Backend, Directions, Inputs, Sampling};

/// Arguments of `graspmap demo`.
#[derive(Debug, Args)]
pub(crate) struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "graspmap-demo", value_name = "DIR")]
    pub out: PathBuf,
    /// Points per generated object.
    #[arg(long, default_value_t = 20000, value_name = "N")]
    pub points: usize,
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 4096, value_name = "K")]
    pub directions: usize,
    /// Rolls per direction.
    #[arg(long, default_value_t = 16, value_name = "M")]
    pub rolls: usize,
    /// Scoring engine.
    #[arg(long, value_parser = super::named::<Backend>(), default_value = "auto")]
    pub backend: Backend,
}

/// Runs `graspmap demo`.
pub(super) fn run(args: DemoArgs, quiet: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    for (name, shape) in [("apple", Shape::Apple), ("cube", Shape::Cube)] {
        let cloud_path = args.out.join(format!("{name}.ply"));
        write_generated(&cloud_path, shape, args.points)?;
        let mut inputs = Inputs::new(&cloud_path);
        inputs.backend = args.backend;
        let prepared = graspmap::prepare(&inputs)?;
        let dir = args.out.join(name);
        // The apple's picture is the paper's Fig. 4d: Q_FSP, a belt about the peduncle (its
        // Q_FS is near 1 wherever an apple can be grasped); the cube's, Q_FS.
        let measure = if name == "apple" { "q_fsp" } else { "q_fs" };
        let map = map_and_draw(
            &prepared,
            &args,
            name,
            &dir,
            format!(
                "generated {name} - {} (max over {} rolls)",
                measure.to_uppercase(),
                args.rolls
            ),
            measure,
            quiet,
        )?;
        if name == "apple" {
            holding(&prepared, &map, &args, &dir, quiet)?;
        }
        if !quiet {
            println!("{name}: {}", super::summary_line(&map));
            println!(
                "{name}: wrote {}, {}, {} and {}",
                cloud_path.display(),
                dir.join("map.csv").display(),
                dir.join("map.json").display(),
                dir.join("map.png").display()
            );
        }
    }
    single_view(&args, quiet)?;
    scene(&args, quiet)
}

/// A table with the generated apple, box and sphere on it (SPEC §15): the scene file and
/// meshes, one camera's labelled view, and the best grasps `plan` finds in it.
fn scene(args: &DemoArgs, quiet: bool) -> anyhow::Result<()> {
    use graspmap::cloud::scan::{load_scene, scan_mesh_labelled, ScanCamera};
    let dir = args.out.join("scene");
    std::fs::create_dir_all(&dir)?;
    let mut placed = String::from("[table]\nheight = 0.0\nsize = [0.6, 0.5]\n");
    for (name, shape, at, yaw) in [
        ("apple", Shape::Apple, [-0.1f32, -0.05], 0.0),
        (
            "box",
            Shape::Box(glam::Vec3::new(0.06, 0.04, 0.1)),
            [0.08, 0.07],
            30.0,
        ),
        ("sphere", Shape::Sphere(0.035), [0.03, -0.12], 0.0),
    ] {
        let (vertices, faces) = graspmap::cloud::generate::mesh(shape);
        let lowest = vertices.iter().map(|v| v.z).fold(f32::INFINITY, f32::min);
        graspmap::base::files::write_atomic(
            &dir.join(format!("{name}.ply")),
            &graspmap::cloud::encode_mesh(&vertices, None, &faces),
        )?;
        placed += &format!(
            "\n[[object]]\nmesh = \"{name}.ply\"\nposition = [{}, {}, {}]\nrpy = [0.0, 0.0, {yaw:.1}]\n",
            at[0],
            at[1],
            0.001 - lowest
        );
    }
    let scene_path = dir.join("scene.toml");
    graspmap::base::files::write_atomic(&scene_path, placed.as_bytes())?;
    let (vertices, faces, labels) = load_scene(&scene_path)?;
    let camera = glam::Vec3::new(0.4, 0.0, 0.5);
    let (points, normals, point_labels) = scan_mesh_labelled(
        &vertices,
        &faces,
        &labels,
        &ScanCamera::new(camera, glam::Vec3::new(0.0, 0.0, 0.03)),
    )?;
    let view = dir.join("view.ply");
    graspmap::base::files::write_atomic(
        &view,
        &graspmap::cloud::encode_labelled(
            &points,
            &normals,
            &point_labels,
            graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
            camera,
        ),
    )?;
    let mut inputs = Inputs::new(&view);
    inputs.backend = args.backend;
    let cloud = graspmap::cloud::load(&view, &inputs.load)?;
    let options = graspmap::workflows::plan::PlanOptions::default();
    let mut scorer = graspmap::score::Scorer::new(args.backend, None)?;
    let plan = graspmap::workflows::plan::plan(&inputs, &cloud, &options, &mut scorer)?;
    let out = dir.join("plan");
    graspmap::workflows::plan::write_plan(&plan, &options, &inputs.gripper, &out)?;
    let grasps = graspmap::workflows::plan::drawn_grasps(&plan, &options.measure)?;
    let title = format!(
        "demo table scene: {} grasps on {} objects, by p_hold",
        plan.grasps.len(),
        plan.objects.len()
    );
    let picture = graspmap::workflows::plan::plan_picture(
        &plan,
        &cloud,
        &inputs.gripper,
        &grasps,
        &options.measure,
        &title,
    );
    graspmap::workflows::plan::write_plan_pictures(&picture, &out, args.backend, None)?;
    if !quiet {
        println!(
            "scene: {} points seen from {camera}, {} objects, {} grasps; wrote {}, {} and {}",
            points.len(),
            plan.objects.len(),
            plan.grasps.len(),
            scene_path.display(),
            out.join("plan.csv").display(),
            out.join("plan.png").display()
        );
    }
    Ok(())
}

/// The generated apple seen by one depth camera, mapped without and with that camera; the
/// single-view maps' `ok` poses are scored on the whole apple to count the false ones.
fn single_view(args: &DemoArgs, quiet: bool) -> anyhow::Result<()> {
    use graspmap::cloud::scan::{scan_mesh, ScanCamera};
    let camera = glam::Vec3::new(0.6, 0.0, 0.1);
    let (vertices, faces) = graspmap::cloud::generate::mesh(Shape::Apple);
    let (points, normals) = scan_mesh(
        &vertices,
        &faces,
        &ScanCamera::new(camera, glam::Vec3::ZERO),
    )?;
    let view_path = args.out.join("apple_view.pcd");
    let bytes = graspmap::cloud::encode_view(
        &points,
        Some(&normals),
        graspmap::cloud::CloudFormat::Pcd(graspmap::cloud::PcdData::Binary),
        Some(camera),
    );
    graspmap::base::files::write_atomic(&view_path, &bytes)?;
    let mut whole = Inputs::new(args.out.join("apple.ply"));
    whole.backend = args.backend;
    let whole = graspmap::prepare(&whole)?;
    for (name, cameras) in [
        ("apple_view_without_camera", vec![]),
        (
            "apple_view_with_camera",
            vec![graspmap::map::pipeline::CameraSource::File],
        ),
    ] {
        let mut inputs = Inputs::new(&view_path);
        inputs.backend = args.backend;
        inputs.cameras = cameras;
        let prepared = graspmap::prepare(&inputs)?;
        let dir = args.out.join(name);
        let map = map_and_draw(
            &prepared,
            args,
            name,
            &dir,
            "apple single view - Q_FS".into(),
            "q_fs",
            quiet,
        )?;
        let ok: Vec<graspmap::Pose> = map
            .poses
            .poses
            .iter()
            .zip(&map.results)
            .filter(|(_, r)| r.status == graspmap::Status::Ok)
            .map(|(p, _)| *p)
            .collect();
        let (on_whole, _) = graspmap::score::score(
            &whole.scene,
            &whole.params,
            &ok,
            None,
            args.backend,
            None,
            &|_| {},
        )?;
        let false_ok = on_whole
            .iter()
            .filter(|r| r.status == graspmap::Status::Collision)
            .count();
        if !quiet {
            println!("{name}: {}", super::summary_line(&map));
            println!(
                "{name}: {} ok poses, {false_ok} of them ({:.1} %) collide with the whole apple; wrote {}",
                ok.len(),
                100.0 * false_ok as f64 / ok.len().max(1) as f64,
                dir.display()
            );
        }
    }
    Ok(())
}

/// The apple's `p_hold` (SPEC §16): the map's picture by it (`map_p_hold.png`) and its
/// interactive page opening on it (`map.html`), the points carried in the page so that it
/// opens from any folder.
fn holding(
    prepared: &graspmap::Prepared,
    map: &graspmap::GraspMap,
    args: &DemoArgs,
    dir: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<()> {
    let c = &prepared.cloud;
    let scene = graspmap::render::MapScene::from_map(
        map,
        &c.points,
        &c.normals,
        "p_hold",
        graspmap::render::Aggregate::Mean,
        0,
    )?;
    let options = graspmap::render::RenderOptions {
        title: format!(
            "generated apple - p_hold, mean over {} rolls ({:.0} g, 20 N a finger)",
            args.rolls,
            prepared.params.hold.mass * 1000.0
        ),
        measure: "p_hold".into(),
        ..Default::default()
    };
    graspmap::render::render(&scene, &options, args.backend, None)?
        .save_png(&dir.join("map_p_hold.png"))?;
    let spec = graspmap::render::PictureSpec {
        measure: "p_hold".into(),
        ..Default::default()
    };
    let page = dir.join("map.html");
    graspmap::render::page::write_map_page(
        map,
        &c.points,
        &c.normals,
        prepared.predicted_flags().as_deref(),
        &spec,
        dir,
        &page,
    )?;
    if !quiet {
        println!(
            "apple: wrote {} and {} (p_hold, the probability that a grasp holds)",
            dir.join("map_p_hold.png").display(),
            page.display()
        );
    }
    Ok(())
}

/// The default map of `prepared` written to `dir`, with its picture (`measure`, the best
/// roll's, the whole sphere; the occluded poses counted in the title).
fn map_and_draw(
    prepared: &graspmap::Prepared,
    args: &DemoArgs,
    name: &str,
    dir: &std::path::Path,
    title: String,
    measure: &str,
    quiet: bool,
) -> anyhow::Result<graspmap::GraspMap> {
    let sampling = Sampling {
        directions: Directions::Fibonacci(args.directions),
        radii: vec![prepared.default_radius()],
        rolls: args.rolls,
    };
    let bar = super::progress_bar(sampling.count(), 1e9, quiet, name);
    let mut map = prepared.map(&sampling, &|done| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    map.write(dir)?;
    let c = &prepared.cloud;
    let scene = graspmap::render::MapScene::from_map(
        &map,
        &c.points,
        &c.normals,
        measure,
        graspmap::render::Aggregate::Max,
        0,
    )?;
    let occluded = map.counts()[&graspmap::Status::Occluded];
    let title = super::picture::with_occluded(title, occluded as u64);
    let options = graspmap::render::RenderOptions {
        title,
        measure: measure.into(),
        ..Default::default()
    };
    graspmap::render::render(&scene, &options, args.backend, None)?
        .save_png(&dir.join("map.png"))?;
    Ok(map)
}
