//! `graspmap info`: what a cloud is, as graspmap reads it.

use clap::Args;

use super::CloudArgs;

/// Arguments of `graspmap info`.
#[derive(Debug, Args)]
pub(crate) struct InfoArgs {
    /// The cloud and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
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
    Ok(())
}
