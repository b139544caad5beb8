//! `graspmap plan`: the best grasps of a scene (SPEC §15).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use graspmap::cloud::segment::SegmentOptions;
use graspmap::workflows::plan::{
    drawn_grasps, plan, plan_picture, write_plan, write_plan_pictures, PlanOptions, Segmentation,
};

use super::{CloudArgs, ScoringArgs};

/// Arguments of `graspmap plan`.
#[derive(Debug, Args)]
pub(crate) struct PlanArgs {
    /// The scene (a view with a table and objects) and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options (with --camera, normals face it and occlusion applies).
    #[command(flatten)]
    pub score: ScoringArgs,
    /// How to split the scene: plane (RANSAC for the support plane, then Euclidean clusters) or labels (the file's label field: 0 the plane, k > 0 object k).
    #[arg(long, value_parser = super::named::<Segmentation>(), default_value = "plane")]
    pub segment: Segmentation,
    /// The segmentation's tolerances.
    #[command(flatten)]
    pub tolerances: SegmentArgs,
    /// The coarse map per object: directions and rolls (approach until contact).
    #[arg(long, value_name = "K,M", default_value = "256,8", value_parser = parse_pair)]
    pub coarse: (usize, usize),
    /// Refinement rounds about the best poses.
    #[arg(long, value_name = "N", default_value_t = 2)]
    pub rounds: usize,
    /// Poses refined about per object and round.
    #[arg(long, value_name = "N", default_value_t = 16)]
    pub keep: usize,
    /// Grasps returned, across all objects.
    #[arg(long, value_name = "K", default_value_t = 5)]
    pub top: usize,
    /// The ranking measure (SPEC §16's p_hold by default; mu_min and tau_g: lowest first).
    #[arg(long, default_value = "p_hold")]
    pub measure: String,
    /// The contact midpoints of returned grasps lie at least this far apart, metres (0: the same contacts at other rolls too).
    #[arg(long, value_name = "D", default_value_t = 0.02)]
    pub min_distance: f32,
    /// Room kept between the object (and its neighbours) and the palm face, fingertips and open pads of every grasp, metres.
    #[arg(long, value_name = "M", default_value_t = graspmap::workflows::plan::DEFAULT_CLEARANCE)]
    pub clearance: f32,
    /// Room kept between the table and every part of the gripper, metres (a fingertip pointing down keeps --clearance more).
    #[arg(long, value_name = "M", default_value_t = graspmap::workflows::plan::DEFAULT_TABLE_CLEARANCE)]
    pub table_clearance: f32,
    /// Rank by logit(p_hold) + W · ln(1 + n), n the object's ok poses whose contacts lie within 5 mm of the grasp's and whose approach is within 46° of its own: grasps a few millimetres of error leave ok first (0: by p_hold alone).
    #[arg(long, value_name = "W", default_value_t = 0.0)]
    pub support: f32,
    /// How far the depth camera's scale may be off, a fraction (0: not checked): the best 64 grasps are ranked by their p_hold averaged over the grasp as planned and as a hand moving in until it touches would execute it were the whole view this much nearer or farther (needs a camera).
    #[arg(long, value_name = "F", default_value_t = PlanOptions::default().depth_scale)]
    pub depth_scale: f32,
    /// Output folder for plan.csv, plan.json, plan_graspnet.npy, plan_poses.npy and the pictures plan.png (the view from its camera) and plan_side.png (from the side).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write no plan.png or plan_side.png.
    #[arg(long)]
    pub no_render: bool,
    /// Also write the view's points and the top grasps as glTF 2.0 binary: nodes points, grasp_0, grasp_1, … in rank order, each grasp's transform its wrist pose.
    #[arg(long, value_name = "FILE.glb")]
    pub glb: Option<PathBuf>,
}

/// The segmentation's tolerances (SPEC §15), for `plan` and `info --segment`; the defaults
/// are the library's.
#[derive(Debug, Args)]
pub(crate) struct SegmentArgs {
    /// Plane inliers lie within this distance, metres.
    #[arg(long, value_name = "M", default_value_t = SegmentOptions::default().plane_tolerance)]
    pub plane_tolerance: f32,
    /// Points closer than this are in one object, metres.
    #[arg(long, value_name = "M", default_value_t = SegmentOptions::default().cluster_tolerance)]
    pub cluster_tolerance: f32,
    /// Clusters of fewer points are dropped.
    #[arg(long, value_name = "N", default_value_t = SegmentOptions::default().min_cluster)]
    pub min_cluster: usize,
}

impl SegmentArgs {
    /// The library's options, RANSAC seeded by `seed`.
    pub(crate) fn options(&self, seed: u64) -> SegmentOptions {
        SegmentOptions {
            plane_tolerance: self.plane_tolerance,
            cluster_tolerance: self.cluster_tolerance,
            min_cluster: self.min_cluster,
            seed,
        }
    }
}

fn parse_pair(s: &str) -> Result<(usize, usize), String> {
    match s
        .split_once(',')
        .map(|(a, b)| (a.trim().parse::<usize>(), b.trim().parse::<usize>()))
    {
        Some((Ok(k), Ok(m))) if k > 0 && m > 0 => Ok((k, m)),
        _ => Err(format!("'{s}' is not K,M (two whole numbers > 0)")),
    }
}

/// Runs `graspmap plan`.
pub(super) fn run(args: PlanArgs, quiet: bool) -> anyhow::Result<()> {
    let settings = super::settings_for(&args.cloud.cloud, &args.cloud.load, &args.score)?;
    let inputs = settings.inputs();
    if let Some(path) = &settings.completed_out {
        graspmap::views::complete::completed_format(path).with_context(|| "--completed-out")?;
    }
    if let Some(path) = &settings.normals_out {
        graspmap::cloud::CloudFormat::from_path(path).with_context(|| "--normals-out")?;
    }
    if let Some(path) = &args.glb {
        super::check_output_file(path, "glb", "--glb")?;
    }
    let start = std::time::Instant::now();
    // Normals to be estimated wait: the plan needs only its objects'.
    let cloud = graspmap::cloud::load(
        &inputs.cloud,
        &graspmap::cloud::LoadOptions {
            defer_normals: true,
            ..graspmap::map::pipeline::load_options(&inputs)
        },
    )?;
    super::warn_all(&cloud.warnings);
    let load_s = start.elapsed().as_secs_f64();
    let options = PlanOptions {
        segmentation: args.segment,
        segment: args.tolerances.options(inputs.load.seed),
        coarse: args.coarse,
        rounds: args.rounds,
        keep: args.keep,
        top: args.top,
        measure: args.measure.clone(),
        min_distance: args.min_distance,
        clearance: args.clearance,
        table_clearance: args.table_clearance,
        support: args.support,
        depth_scale: args.depth_scale,
        keep_completed: settings.completed_out.is_some(),
        ..Default::default()
    };
    let mut scorer = graspmap::score::Scorer::new(inputs.backend, inputs.adapter.as_deref())?;
    let mut p = plan(&inputs, &cloud, &options, &mut scorer)?;
    p.timings.insert(0, ("load", load_s));
    let t = std::time::Instant::now();
    write_plan(&p, &options, &inputs.gripper, &args.out)?;
    if !args.no_render || args.glb.is_some() {
        let grasps = drawn_grasps(&p, &options.measure)?;
        let title = format!(
            "plan of {}: {} grasps on {} objects, by {}",
            graspmap::render::picture::object_name(&inputs.cloud),
            p.grasps.len(),
            p.objects.len(),
            options.measure
        );
        let picture = plan_picture(
            &p,
            &cloud,
            &inputs.gripper,
            &grasps,
            &options.measure,
            &title,
        );
        if !args.no_render {
            write_plan_pictures(
                &picture,
                &args.out,
                inputs.backend,
                inputs.adapter.as_deref(),
            )?;
        }
        if let Some(path) = &args.glb {
            graspmap::render::plan::export_plan_glb(path, &picture)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    if let (Some(path), Some(c)) = (&settings.completed_out, &p.completed) {
        c.write(path).with_context(|| "writing --completed-out")?;
    }
    super::write_normals(&settings, &cloud)?;
    p.timings.push(("write", t.elapsed().as_secs_f64()));
    if !quiet {
        if let Some(note) = &p.note {
            println!("no grasp: {note}");
        }
        println!(
            "wrote {} ({} grasps of {} objects; {})",
            args.out.join("plan.csv").display(),
            p.grasps.len(),
            p.objects.len(),
            p.timings
                .iter()
                .map(|(k, v)| format!("{k} {:.0} ms", v * 1e3))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}
