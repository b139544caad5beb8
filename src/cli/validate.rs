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
    /// Trials CSV: px,py,pz,qx,qy,qz,qw plus held (0/1; stable, blocked optional, as
    /// graspmap-sim writes them) or the grades q_b,q_s,q_dmg,q_est (0/1, 0/1, 1..5, 1..5).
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
    let (trials, warnings) = validate::read_trials(&args.trials)?;
    super::warn_all(&warnings);
    let prepared = graspmap::prepare(&inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    let (map, v) = validate::validate(
        &prepared,
        &trials,
        &args.measure,
        args.tolerance,
        &args.trials,
    )?;
    std::fs::create_dir_all(&args.out)?;
    graspmap::base::files::write_atomic(
        &args.out.join("trials.csv"),
        validate::trials_csv(&map, &trials, &v)?.as_bytes(),
    )?;
    graspmap::base::files::write_atomic(
        &args.out.join("validation.json"),
        serde_json::to_string_pretty(&v)?.as_bytes(),
    )?;
    if let Some(grades) = &trials.grades {
        let get = graspmap::render::scene::measure_reader(&args.measure)?;
        let points: Vec<(f32, f32)> = map
            .results
            .iter()
            .zip(grades)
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
    }
    if !quiet {
        print_outcomes(&v);
        if trials.grades.is_some() {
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
        }
        let png = if trials.grades.is_some() {
            " and validation.png"
        } else {
            ""
        };
        println!(
            "wrote {}/trials.csv, validation.json{png}",
            args.out.display()
        );
    }
    Ok(())
}

/// The measures' rankings against `held`: top-k success and ROC AUC, beside random `ok`.
fn print_outcomes(v: &validate::Validation) {
    let o = &v.outcomes;
    let pct = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:.0} %", 100.0 * x));
    println!(
        "{} trials, {} blocked, {} executed ok; held by a random ok pose: {}",
        v.trials,
        o.blocked,
        o.executed_ok,
        pct(o.random_ok)
    );
    let ks: Vec<usize> = o
        .held
        .values()
        .next()
        .map(|r| r.top.keys().copied().collect())
        .unwrap_or_default();
    print!("  {:<10}", "measure");
    for k in &ks {
        print!(" {:>7}", format!("top {k}"));
    }
    println!(" {:>7}", "AUC");
    for (m, r) in &o.held {
        print!("  {m:<10}");
        for k in &ks {
            print!(" {:>7}", pct(r.top.get(k).copied()));
        }
        println!(
            " {:>7}",
            r.auc.map_or("-".to_string(), |a| format!("{a:.3}"))
        );
    }
}
