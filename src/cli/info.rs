//! `graspmap info`: what a cloud is, as graspmap reads it.

use clap::Args;
use graspmap::base::names::Named;

use super::CloudArgs;

/// Arguments of `graspmap info`.
#[derive(Debug, Args)]
pub(crate) struct InfoArgs {
    /// The cloud and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Split the cloud as a scene (SPEC §15): plane (RANSAC for the support plane, then Euclidean clusters); prints the plane and each object.
    #[arg(long, value_name = "plane")]
    pub segment: Option<String>,
    /// The segmentation's tolerances.
    #[command(flatten)]
    pub tolerances: super::plan::SegmentArgs,
    /// Segmentation: the RANSAC seed.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub segment_seed: u64,
    /// With --segment plane: write each object's points and the points completion predicts for its unseen side (SPEC §10; the camera from the file), with a label field: 0 seen, 1 predicted (.ply or .pcd).
    #[arg(long, value_name = "FILE", requires = "segment")]
    pub completed_out: Option<std::path::PathBuf>,
    /// How --completed-out completes each object: symmetry, box, cylinder, prism or auto [default: auto] (mirror needs no plane: use map).
    #[arg(long, value_parser = super::named::<graspmap::views::complete::Completion>(), requires = "completed_out")]
    pub complete: Option<graspmap::views::complete::Completion>,
}

/// Runs `graspmap info`.
pub(super) fn run(args: InfoArgs) -> anyhow::Result<()> {
    let cloud = graspmap::cloud::load(&args.cloud.cloud, &args.cloud.load_options()?)?;
    super::warn_all(&cloud.warnings);
    let (lo, hi) = cloud.bounds();
    let size = (hi - lo) * 1000.0;
    println!("file:        {}", args.cloud.cloud.display());
    println!("points:      {}", cloud.points.len());
    println!("faces:       {}", cloud.face_count);
    println!(
        "extents:     {:.1} × {:.1} × {:.1} mm (min {:?}, max {:?})",
        size.x,
        size.y,
        size.z,
        lo.to_array(),
        hi.to_array()
    );
    println!(
        "c_m:         {:?} ({:?})",
        cloud.com.to_array(),
        cloud.com_source
    );
    println!(
        "R_max:       {:.2} mm (L = {:.2} mm)",
        cloud.r_max * 1000.0,
        2.0 * cloud.r_max * 1000.0
    );
    println!(
        "normals:     {:?}, {} bad normal(s) replaced",
        cloud.normals_source, cloud.bad_normals
    );
    match args.segment.as_deref() {
        None => {}
        Some("plane") => {
            let options = args.tolerances.options(args.segment_seed);
            let s =
                graspmap::cloud::segment::segment_plane(&cloud.points, cloud.viewpoint, &options)?;
            match &s.plane {
                Some(p) => println!(
                    "plane:       normal {:?}, offset {:.4} m, {} inliers",
                    p.normal.to_array(),
                    p.offset,
                    s.plane_points.len()
                ),
                None => println!("plane:       none found"),
            }
            for (k, idx) in s.objects.iter().enumerate() {
                let pts: Vec<glam::Vec3> = idx.iter().map(|&i| cloud.points[i]).collect();
                let (lo, hi) = graspmap::cloud::bounds(&pts);
                let c = (lo + hi) * 0.5;
                let e = (hi - lo) * 1000.0;
                println!(
                    "object {:<4} {} points, centre {:?}, extent {:.1} × {:.1} × {:.1} mm",
                    k + 1,
                    idx.len(),
                    c.to_array(),
                    e.x,
                    e.y,
                    e.z
                );
            }
            if s.objects.is_empty() {
                println!(
                    "objects:     none (every cluster has fewer than {} points)",
                    args.tolerances.min_cluster
                );
            }
            if s.dropped > 0 {
                println!(
                    "dropped:     {} points in clusters under {} points",
                    s.dropped, args.tolerances.min_cluster
                );
            }
            if let Some(path) = &args.completed_out {
                let complete = args
                    .complete
                    .unwrap_or(graspmap::views::complete::Completion::Auto);
                let camera = cloud.viewpoint.ok_or_else(|| {
                    anyhow::anyhow!("--completed-out: {} records no camera (a PCD VIEWPOINT or the PLY camera comment scan writes)", args.cloud.cloud.display())
                })?;
                let (done, tried) = graspmap::workflows::plan::complete_objects(
                    &cloud,
                    &s,
                    camera,
                    complete,
                    graspmap::map::pipeline::DEFAULT_OCCLUSION_MARGIN,
                )?;
                done.write(path)?;
                let predicted = done.labels.iter().filter(|&&l| l == 1).count();
                println!(
                    "completed:   {} ({}), {predicted} points predicted; wrote {}",
                    done.methods.join(", "),
                    complete.name(),
                    path.display()
                );
                for (k, candidates) in tried.iter().enumerate() {
                    for c in candidates {
                        let verdict = c.note.as_ref().map_or_else(
                            || {
                                format!(
                                    "fits, {:.1} mm from the points on average, {:.1} % where the camera saw free space",
                                    c.residual * 1000.0,
                                    c.violations * 100.0
                                )
                            },
                            |n| format!("not taken: {n}"),
                        );
                        println!("object {:<4} {}: {verdict}", k + 1, c.method);
                    }
                }
            }
        }
        Some(other) => anyhow::bail!("--segment: expected plane, got '{other}'"),
    }
    Ok(())
}
