//! `graspmap map`: every pose on shells about the object.

use std::path::PathBuf;

use clap::Args;
use graspmap::map::pipeline::RadiusSpec;
use graspmap::Sampling;

use super::picture::{self, PictureArgs};
use super::{CloudArgs, GridArgs, ScoringArgs};

/// Arguments of `graspmap map`.
#[derive(Debug, Args)]
pub(crate) struct MapArgs {
    /// The object and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options.
    #[command(flatten)]
    pub score: ScoringArgs,
    /// The pose grid.
    #[command(flatten)]
    pub grid: GridArgs,
    /// Output folder for map.csv, map.json and map.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write no map.png.
    #[arg(long)]
    pub no_render: bool,
    /// How map.png is drawn.
    #[command(flatten)]
    pub picture: PictureArgs,
}

/// Runs `graspmap map`.
pub(super) fn run(args: MapArgs, quiet: bool) -> anyhow::Result<()> {
    let settings = super::settings_for(&args.cloud.cloud, &args.cloud.load, &args.score)?;
    let inputs = settings.inputs();
    let (directions, radius, rolls) = args.grid.parse()?;
    let picture = args.picture.picture()?;
    if !args.no_render {
        super::check_measure(&picture.measure, &inputs)?;
    }
    let prepared = graspmap::prepare(&inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    let radii = match &radius {
        RadiusSpec::Auto(step) => prepared.auto_radii(*step)?,
        RadiusSpec::Default => vec![prepared.default_radius()],
        RadiusSpec::List(r) => r.clone(),
    };
    let sampling = Sampling {
        directions,
        radii,
        rolls,
    };
    sampling.validate()?;
    super::write_clouds(&settings, &prepared)?;
    let work = sampling.count() as f64
        * prepared.scene.total_points() as f64
        * super::evaluations_per_pose(&inputs);
    let bar = super::progress_bar(sampling.count(), work, quiet, "scoring");
    let progress = |done: usize| bar.set_position(done as u64);
    let mut map = match radius {
        RadiusSpec::Auto(step) => prepared.map_auto(directions, rolls, step, &progress)?,
        _ => prepared.map(&sampling, &progress)?,
    };
    bar.finish_and_clear();
    super::write_map(&mut map, &args.out, quiet)?;
    if let Some(html) = &picture.html {
        let c = &prepared.cloud;
        graspmap::render::page::write_map_page(
            &map,
            &c.points,
            &c.normals,
            prepared.predicted_flags().as_deref(),
            &picture,
            &args.out,
            html,
        )?;
        if !quiet {
            println!("wrote {}", html.display());
        }
    }
    if !args.no_render {
        let p = &picture;
        let c = &prepared.cloud;
        let scene = graspmap::render::MapScene::from_map(
            &map,
            &c.points,
            &c.normals,
            &p.measure,
            p.aggregate,
            p.shell,
        )?;
        let png = args.out.join("map.png");
        let engine = picture::draw(
            &scene,
            &args.picture,
            &picture::with_occluded(
                picture::object_name(&args.cloud.cloud),
                map.counts()[&graspmap::Status::Occluded] as u64,
            ),
            inputs.backend,
            inputs.adapter.as_deref(),
            &png,
        )?;
        if !quiet {
            println!("drew {} ({engine})", png.display());
        }
    }
    Ok(())
}
