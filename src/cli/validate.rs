//! `graspmap validate`: the measures against physical trials (Eq. 5 and 6).

use std::path::PathBuf;

use clap::Args;
use graspmap::workflows::{plot, validate};

use super::{CloudArgs, ScoringArgs};

/// Arguments of `graspmap validate`.
#[derive(Debug, Args)]
pub(crate) struct ValidateArgs {
    /// The object and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options.
    #[command(flatten)]
    pub score: ScoringArgs,
    /// Trials CSV: px,py,pz,qx,qy,qz,qw,q_b,q_s,q_dmg,q_est (0/1, 0/1, 1..5, 1..5).
    #[arg(long, value_name = "trials.csv")]
    pub trials: PathBuf,
    /// The measure compared with Q_PHYS.
    #[arg(long, default_value = "q_fs")]
    pub measure: String,
    /// Eq. 6's tolerance: a trial agrees when |Q_PHYS − Q| ≤ this.
    #[arg(long, default_value_t = 0.1)]
    pub tolerance: f32,
    /// Output folder for trials.csv, validation.json and validation.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `graspmap validate`.
pub(super) fn run(args: ValidateArgs, quiet: bool) -> anyhow::Result<()> {
    let inputs = super::inputs(&args.cloud, &args.score)?;
    super::check_measure(&args.measure, &inputs)?;
    let (poses, grades, warnings) = validate::read_trials(&args.trials)?;
    super::warn_all(&warnings);
    let prepared = graspmap::prepare(&inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    let (map, v) = validate::validate(
        &prepared,
        poses,
        &grades,
        &args.measure,
        args.tolerance,
        &args.trials,
    )?;
    std::fs::create_dir_all(&args.out)?;
    graspmap::map::write_atomic(
        &args.out.join("trials.csv"),
        validate::trials_csv(&map, &grades, &v)?.as_bytes(),
    )?;
    graspmap::map::write_atomic(
        &args.out.join("validation.json"),
        serde_json::to_string_pretty(&v)?.as_bytes(),
    )?;
    let get = graspmap::render::scene::measure_reader(&args.measure)?;
    let points: Vec<(f32, f32)> = map
        .results
        .iter()
        .zip(&grades)
        .map(|(r, g)| (get(r), g.q_phys()))
        .collect();
    let title = format!(
        "Q_PHYS vs {} - {:.0} % within {}",
        args.measure.to_uppercase(),
        v.correlated[&args.measure],
        args.tolerance
    );
    plot::scatter(
        &points,
        args.tolerance,
        &args.measure.to_uppercase(),
        &title,
    )
    .save_png(&args.out.join("validation.png"))?;
    if !quiet {
        println!(
            "{} trials; Correlated(%) (Eq. 6, tolerance {}):",
            v.trials, v.tolerance
        );
        for (m, pct) in &v.correlated {
            println!(
                "  {:<6} {pct:6.1} %{}",
                m,
                if *m == args.measure { "  (chosen)" } else { "" }
            );
        }
        println!(
            "wrote {}/trials.csv, validation.json and validation.png",
            args.out.display()
        );
    }
    Ok(())
}
