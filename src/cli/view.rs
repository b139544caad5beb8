//! `graspmap view`: a map folder, or a plan folder, as one self-contained interactive page.

use std::path::PathBuf;

use clap::Args;

use super::picture::PageArgs;

/// Arguments of `graspmap view`.
#[derive(Debug, Args)]
pub(crate) struct ViewArgs {
    /// A folder written by `graspmap map`, `score`, `batch` or graspmap-sim (map.csv, map.json), or by `graspmap plan` (plan.csv, plan.json).
    pub map_dir: PathBuf,
    /// The object's cloud, or the plan's view [default: the file map.json or plan.json names].
    #[arg(long, value_name = "CLOUD")]
    pub cloud: Option<PathBuf>,
    /// The page to write: one HTML file that works offline [default: map.html, or plan.html for a plan].
    #[arg(long, value_name = "FILE.html")]
    pub out: Option<PathBuf>,
    /// The page's first look (a map's).
    #[command(flatten)]
    pub page: PageArgs,
}

/// Runs `graspmap view`.
pub(super) fn run(args: ViewArgs, quiet: bool) -> anyhow::Result<()> {
    let dir = &args.map_dir;
    let is = |name: &str| dir.join(name).is_file();
    let out = if is("plan.csv") && is("plan.json") {
        let out = args.out.unwrap_or_else(|| PathBuf::from("plan.html"));
        graspmap::workflows::plan::write_plan_page(dir, args.cloud.as_deref(), &out)?;
        out
    } else if is("map.json") && (is("map.csv") || is("map.parquet")) {
        let out = args.out.unwrap_or_else(|| PathBuf::from("map.html"));
        let spec = args.page.picture()?;
        graspmap::render::page::write_dir_page(dir, args.cloud.as_deref(), &spec, &out)?;
        out
    } else {
        anyhow::bail!(
            "{} is neither a map folder (map.csv or map.parquet, and map.json) nor a plan folder (plan.csv and plan.json)",
            dir.display()
        );
    };
    if !quiet {
        println!("wrote {}", out.display());
    }
    Ok(())
}
