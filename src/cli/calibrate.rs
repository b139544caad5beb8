//! `graspmap calibrate`: a `p_hold` model fitted from executed trials (SPEC §16).

use std::path::PathBuf;

use clap::Args;
use graspmap::workflows::calibrate::{calibrate_files, CalibrateOptions, DEFAULT_FEATURES};

/// Arguments of `graspmap calibrate`.
#[derive(Debug, Args)]
pub(crate) struct CalibrateArgs {
    /// Executed trials: graspmap-sim's trials.csv (floating or --table pick trials) or picks.csv, carrying the map's holding columns; each file (or its object column) is one object.
    #[arg(required = true, value_name = "TRIALS.csv")]
    pub trials: Vec<PathBuf>,
    /// The model's features, comma-separated (tip_depth, opposition, mu_min, torque_ratio, grip_ratio, tau_g, fca, sd, width).
    #[arg(long, value_name = "A,B,…", value_delimiter = ',', default_values_t = DEFAULT_FEATURES.map(String::from))]
    pub features: Vec<String>,
    /// The L2 penalty on the standardised weights.
    #[arg(long, value_name = "L2", default_value_t = CalibrateOptions::default().l2)]
    pub l2: f64,
    /// The model file to write (JSON; --hold-model reads it).
    #[arg(long, value_name = "model.json")]
    pub out: PathBuf,
}

/// Runs `graspmap calibrate`.
pub(super) fn run(args: CalibrateArgs, quiet: bool) -> anyhow::Result<()> {
    let command = std::iter::once("graspmap".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let options = CalibrateOptions {
        features: args.features,
        l2: args.l2,
        command,
    };
    let doc = calibrate_files(&args.trials, &args.out, &options)?;
    if !quiet {
        let v = &doc["validation"]["leave_one_object_out"];
        let t = &doc["trained_on"];
        println!(
            "fitted on {} trials of {} objects ({} held); leave-one-object-out median ROC AUC {}; wrote {}",
            t["trials"],
            t["objects"].as_array().map_or(0, |o| o.len()),
            t["held"],
            v["median_auc"].as_f64().map_or("-".into(), |a| format!("{a:.3}")),
            args.out.display()
        );
    }
    Ok(())
}
