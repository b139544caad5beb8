//! `graspmap batch`: one map per object of files, folders and manifests (SPEC §12).

use std::path::PathBuf;

use clap::Args;
use graspmap::workflows::batch::{self, BatchOptions, Shard};
use indicatif::{ProgressBar, ProgressStyle};

use super::{GridArgs, LoadArgs, ScoringArgs};

/// Arguments of `graspmap batch`.
#[derive(Debug, Args)]
pub(crate) struct BatchArgs {
    /// Cloud files, folders of them, or manifest CSVs (a `path` column, optional `com`, `peduncle`, `sample` columns).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// How every cloud is read (a manifest's columns override --com and --sample).
    #[command(flatten)]
    pub load: LoadArgs,
    /// Scoring options (a manifest's `peduncle` column overrides --peduncle).
    #[command(flatten)]
    pub score: ScoringArgs,
    /// The pose grid (the default shell is each object's own R_max + 0.005).
    #[command(flatten)]
    pub grid: GridArgs,
    /// Also write map.parquet (typed columns, zstd) beside map.csv and map.json.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: FormatArg,
    /// This job's share of the sorted objects: K/N (1-based), or auto (a Slurm job array, or a Kubernetes Indexed Job with --shards).
    #[arg(long, value_name = "K/N|auto", default_value = "1/1")]
    pub shard: String,
    /// The number of shards of a Kubernetes Indexed Job (its completions), with --shard auto.
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Map every object again, even those finished with the same settings.
    #[arg(long)]
    pub force: bool,
    /// Output folder: one map folder per object (named by its file stem) and batch.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FormatArg {
    /// map.csv and map.json.
    Csv,
    /// map.parquet too.
    Parquet,
}

/// Runs `graspmap batch`; an object that fails is reported and the rest go on, and the
/// command then fails at the end.
pub(super) fn run(args: BatchArgs, quiet: bool) -> anyhow::Result<()> {
    let shard = if args.shard == "auto" {
        Shard::from_env(|k| std::env::var(k).ok(), args.shards)
            .map_err(|e| anyhow::anyhow!("invalid --shard auto: {e}"))?
    } else {
        Shard::parse(&args.shard).map_err(|e| anyhow::anyhow!("invalid --shard: {e}"))?
    };
    let inputs = super::inputs_for(std::path::Path::new(""), &args.load, &args.score)?;
    let (directions, radius, rolls) = args.grid.parse()?;
    let objects = batch::gather(&args.inputs)?;
    let options = BatchOptions {
        inputs,
        directions,
        rolls,
        radius,
        parquet: args.format == FormatArg::Parquet,
        force: args.force,
        shard,
    };
    let mine = (0..objects.len()).filter(|&i| shard.takes(i)).count();
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(mine as u64);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} objects, {eta} left")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message("batch");
        bar
    };
    let report = batch::run(&objects, &options, &args.out, &|r| {
        if r.status == "failed" {
            bar.suspend(|| eprintln!("error: {}", r.error.as_deref().unwrap_or("")));
        }
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let name = args.out.join(shard.report_name());
    if !quiet {
        println!(
            "{} objects (shard {} of {}) in {:.1} s on {} ({}): done {}, skipped {}, failed {}; wrote {}",
            report.objects.len(),
            report.shard,
            report.shards,
            report.seconds,
            report.backend,
            report.adapter,
            report.counts["done"],
            report.counts["skipped"],
            report.failed(),
            name.display()
        );
    }
    anyhow::ensure!(
        report.failed() == 0,
        "{} of {} objects failed (see {})",
        report.failed(),
        report.objects.len(),
        name.display()
    );
    Ok(())
}
