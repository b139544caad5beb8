//! `graspmap best`: the ranked best grasps of a map, for planners.

use std::path::PathBuf;

use clap::Args;
use graspmap::map::folder::MapTable;
use graspmap::workflows::best::{self, BestOptions};

/// Arguments of `graspmap best`.
#[derive(Debug, Args)]
pub(crate) struct BestArgs {
    /// A map folder.
    pub map_dir: PathBuf,
    /// The ranking measure.
    #[arg(long, default_value = "q_fsp")]
    pub measure: String,
    /// How many grasps.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// Non-maximum suppression: no two kept grasps within D metres and 15° of each other.
    #[arg(long, value_name = "D")]
    pub min_distance: Option<f32>,
    /// The object id written in the graspnet rows.
    #[arg(long, default_value_t = 0)]
    pub object_id: u32,
    /// Output folder [default: MAP_DIR/best].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Runs `graspmap best`.
pub(super) fn run(args: BestArgs, quiet: bool) -> anyhow::Result<()> {
    let table = MapTable::read(&args.map_dir)?;
    let options = BestOptions {
        measure: args.measure.clone(),
        top: args.top,
        min_distance: args.min_distance,
    };
    let rows = best::best(&table, &options)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.map_dir.join("best"));
    best::write_best(
        &table,
        &rows,
        &options,
        &args.map_dir,
        &out,
        args.object_id as f32,
    )?;
    if !quiet {
        let score = table.column(&args.measure)?;
        for (rank, &i) in rows.iter().enumerate() {
            let p = &table.poses[i];
            println!(
                "{rank:>3}: pose {i:>6}  {} {:.4}  at {:?}",
                args.measure,
                score[i],
                p.origin.to_array()
            );
        }
        println!(
            "wrote {}/best.csv, best.json, best_graspnet.npy and best_poses.npy",
            out.display()
        );
    }
    Ok(())
}
