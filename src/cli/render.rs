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
    /// Draw the map's gripper (its boxes, SPEC §2 or §14) as a wire frame at this pose: a pose index of map.csv, or best (the ok pose with the largest --measure).
    #[arg(long, value_name = "POSE")]
    pub gripper_at: Option<String>,
}

/// Runs `graspmap render`.
pub(super) fn run(args: RenderArgs, quiet: bool) -> anyhow::Result<()> {
    let p = args.picture.picture()?;
    let mut scene = MapScene::from_dir(
        &args.map_dir,
        args.cloud.as_deref(),
        &p.measure,
        p.aggregate,
        p.shell,
    )?;
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(args.map_dir.join("map.json"))?)?;
    if let Some(which) = &args.gripper_at {
        let table = graspmap::map::folder::MapTable::read(&args.map_dir)?;
        let i = graspmap::render::scene::pose_named(&table, which, &p.measure)?;
        let gripper: graspmap::Gripper =
            serde_json::from_value(json["gripper"].clone()).map_err(|e| {
                anyhow::anyhow!(
                    "{}: key gripper: {e}",
                    args.map_dir.join("map.json").display()
                )
            })?;
        scene.hand = graspmap::render::scene::hand_at(&gripper, &table.poses[i]);
    }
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
    if let Some(html) = &p.html {
        graspmap::render::page::write_dir_page(&args.map_dir, args.cloud.as_deref(), &p, html)?;
        if !quiet {
            println!("wrote {}", html.display());
        }
    }
    Ok(())
}
