//! `graspmap gripper-sweep`: one map per gripper variant, compared in a table and a plot.

use std::path::PathBuf;

use clap::Args;
use graspmap::workflows::{plot, sweep};
use graspmap::{Directions, Gripper, Sampling};

use super::{CloudArgs, ScoringArgs};

/// Arguments of `graspmap gripper-sweep`.
#[derive(Debug, Args)]
pub(crate) struct SweepArgs {
    /// The object and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options (--gripper is the base every variant starts from).
    #[command(flatten)]
    pub score: ScoringArgs,
    /// A gripper key swept FROM to TO in STEPS values, e.g. opening=0.05:0.12:8 (repeat for a grid).
    #[arg(long, value_name = "KEY=FROM:TO:STEPS", value_parser = sweep::Vary::parse, required = true)]
    pub vary: Vec<sweep::Vary>,
    /// The measure summarised.
    #[arg(long, default_value = "q_fs")]
    pub measure: String,
    /// A pose is graspable when the measure is above this.
    #[arg(long, default_value_t = 0.5)]
    pub threshold: f32,
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 1024, value_name = "K")]
    pub directions: usize,
    /// Rolls per direction.
    #[arg(long, default_value_t = 8, value_name = "M")]
    pub rolls: usize,
    /// Output folder: one map folder per variant, sweep.csv, sweep.md, sweep.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `graspmap gripper-sweep`.
pub(super) fn run(args: SweepArgs, quiet: bool) -> anyhow::Result<()> {
    let base_inputs = super::inputs(&args.cloud, &args.score)?;
    super::check_measure(&args.measure, &base_inputs)?;
    let variants = sweep::variants(&base_inputs.gripper, &args.vary)?;
    let mut prepared = graspmap::prepare(&base_inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    let sampling = Sampling {
        directions: Directions::Fibonacci(args.directions),
        radii: vec![prepared.default_radius()],
        rolls: args.rolls,
    };
    sampling.validate()?;
    let mut rows = Vec::new();
    for (label, gripper) in &variants {
        set_gripper(&mut prepared, gripper);
        let mut map = prepared.map(&sampling, &|_| {})?;
        map.write(&args.out.join(label.replace(',', "_")))?;
        let row = sweep::summarise(label, gripper, &map, &args.measure, args.threshold)?;
        if !quiet {
            println!(
                "{label}: graspable {:.1} %, mean {:.3}, max {:.3}",
                100.0 * row.graspable_fraction,
                row.mean,
                row.max
            );
        }
        rows.push(row);
    }
    let (csv, md) = sweep::tables(&rows, &args.measure, args.threshold);
    graspmap::base::files::write_atomic(&args.out.join("sweep.csv"), csv.as_bytes())?;
    graspmap::base::files::write_atomic(&args.out.join("sweep.md"), md.as_bytes())?;
    let bars: Vec<(String, f32)> = rows
        .iter()
        .map(|r| (r.variant.clone(), r.graspable_fraction as f32))
        .collect();
    let title = format!(
        "graspable fraction ({} > {})",
        args.measure.to_uppercase(),
        args.threshold
    );
    plot::bars(&bars, "fraction", &title).save_png(&args.out.join("sweep.png"))?;
    if !quiet {
        print!("{md}");
        println!(
            "wrote {}/sweep.csv, sweep.md and sweep.png",
            args.out.display()
        );
    }
    Ok(())
}

fn set_gripper(prepared: &mut graspmap::Prepared, gripper: &Gripper) {
    prepared.params.gripper = gripper.clone();
    prepared.inputs.gripper = gripper.clone();
}
