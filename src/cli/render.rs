//! `graspmap render`: a picture of a map folder.

use std::path::PathBuf;

use clap::Args;
use graspmap::render::MapScene;
use graspmap::Backend;

use super::picture::{self, PictureArgs};

/// Arguments of `graspmap render`.
#[derive(Debug, Args)]
pub(crate) struct RenderArgs {
    /// A folder written by `graspmap map` or `graspmap score` (map.csv, map.json).
    pub map_dir: PathBuf,
    /// How to draw it.
    #[command(flatten)]
    pub picture: PictureArgs,
    /// The object's cloud [default: the file map.json names].
    #[arg(long, value_name = "CLOUD")]
    pub cloud: Option<PathBuf>,
    /// Drawing engine: auto (a real GPU when present, else the CPU ray caster), cpu or gpu.
    #[arg(long, value_parser = super::named::<Backend>(), default_value = "auto")]
    pub backend: Backend,
    /// Use the GPU adapter whose name contains NAME.
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png", default_value = "map.png")]
    pub out: PathBuf,
}

/// Runs `graspmap render`.
pub(super) fn run(args: RenderArgs, quiet: bool) -> anyhow::Result<()> {
    let p = args.picture.picture()?;
    let scene = MapScene::from_dir(
        &args.map_dir,
        args.cloud.as_deref(),
        &p.measure,
        p.aggregate,
        p.shell,
    )?;
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(args.map_dir.join("map.json"))?)?;
    let name = picture::with_occluded(
        picture::object_name(std::path::Path::new(
            json["cloud"].as_str().unwrap_or("object"),
        )),
        json["summary"]["counts"]["occluded"].as_u64().unwrap_or(0),
    );
    let engine = picture::draw(
        &scene,
        &args.picture,
        &name,
        args.backend,
        args.adapter.as_deref(),
        &args.out,
    )?;
    if !quiet {
        println!("drew {} ({engine})", args.out.display());
    }
    Ok(())
}
