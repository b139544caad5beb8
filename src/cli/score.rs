//! `graspmap score`: the poses of a CSV file.

use std::path::PathBuf;

use clap::Args;
use graspmap::map::SamplingInfo;

use super::{CloudArgs, ScoringArgs};

/// Arguments of `graspmap score`.
#[derive(Debug, Args)]
pub(crate) struct ScoreArgs {
    /// The object and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options.
    #[command(flatten)]
    pub score: ScoringArgs,
    /// CSV with the header px,py,pz,qx,qy,qz,qw (extra columns are carried through).
    #[arg(long, value_name = "POSES.csv")]
    pub poses: PathBuf,
    /// Output folder for map.csv and map.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `graspmap score`.
pub(super) fn run(args: ScoreArgs, quiet: bool) -> anyhow::Result<()> {
    let settings = super::settings_for(&args.cloud.cloud, &args.cloud.load, &args.score)?;
    let inputs = settings.inputs();
    let (poses, warnings) = graspmap::map::poses_csv::read_poses_csv(&args.poses)?;
    super::warn_all(&warnings);
    let prepared = graspmap::prepare(&inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    super::write_clouds(&settings, &prepared)?;
    let n = poses.poses.len();
    let bar = super::progress_bar(
        n,
        n as f64 * prepared.scene.total_points() as f64 * super::evaluations_per_pose(&inputs),
        quiet,
        "scoring",
    );
    let sampling = SamplingInfo {
        kind: "file".into(),
        directions: None,
        direction_count: None,
        rolls: None,
        radii: None,
        poses_file: Some(args.poses.clone()),
    };
    let mut map = prepared.score(poses, sampling, &|done| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    super::write_map(&mut map, &args.out, quiet)?;
    Ok(())
}
