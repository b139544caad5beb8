//! `graspmap view`: a map folder as one self-contained interactive page.

use std::path::PathBuf;

use clap::Args;

use super::picture::PageArgs;

/// Arguments of `graspmap view`.
#[derive(Debug, Args)]
pub(crate) struct ViewArgs {
    /// A folder written by `graspmap map`, `score`, `batch` or graspmap-sim (map.csv, map.json).
    pub map_dir: PathBuf,
    /// The object's cloud [default: the file map.json names].
    #[arg(long, value_name = "CLOUD")]
    pub cloud: Option<PathBuf>,
    /// The page to write: one HTML file that works offline.
    #[arg(long, value_name = "FILE.html", default_value = "map.html")]
    pub out: PathBuf,
    /// The page's first look.
    #[command(flatten)]
    pub page: PageArgs,
}

/// Runs `graspmap view`.
pub(super) fn run(args: ViewArgs, quiet: bool) -> anyhow::Result<()> {
    let spec = args.page.picture()?;
    graspmap::render::page::write_dir_page(&args.map_dir, args.cloud.as_deref(), &spec, &args.out)?;
    if !quiet {
        println!("wrote {}", args.out.display());
    }
    Ok(())
}
