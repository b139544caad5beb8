//! `graspmap map`: every pose on shells about the object.

use std::path::PathBuf;

use clap::Args;
use graspmap::pipeline::RadiusSpec;
use graspmap::{Directions, Sampling};

use super::picture::{self, PictureArgs};
use super::{CloudArgs, ScoringArgs};

/// Arguments of `graspmap map`.
#[derive(Debug, Args)]
pub(crate) struct MapArgs {
    /// The object and how to read it.
    #[command(flatten)]
    pub cloud: CloudArgs,
    /// Scoring options.
    #[command(flatten)]
    pub score: ScoringArgs,
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 4096, value_name = "K")]
    pub directions: usize,
    /// Direction grid instead of --directions: fibonacci:K or latlong:NLAT,NLON.
    #[arg(long, value_name = "SPEC")]
    pub grid: Option<String>,
    /// Rolls per direction (ψ = mπ/M).
    #[arg(long, default_value_t = 16, value_name = "M")]
    pub rolls: usize,
    /// Shell radii about the centre of mass in metres, comma-separated, or auto[:STEP] (approach until contact, shells every STEP, default 0.005) [default: R_max + 0.005].
    #[arg(long, value_name = "R[,R…]|auto[:STEP]", allow_hyphen_values = true)]
    pub radius: Option<String>,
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
    let inputs = super::inputs(&args.cloud, &args.score)?;
    let directions = match &args.grid {
        Some(spec) => Directions::parse(spec)?,
        None => Directions::Fibonacci(args.directions),
    };
    if !args.no_render {
        super::check_measure(&args.picture.measure, &inputs)?;
    }
    let prepared = graspmap::prepare(&inputs)?;
    super::warn_all(&prepared.cloud.warnings);
    let radius = args
        .radius
        .as_deref()
        .map(RadiusSpec::parse)
        .transpose()
        .map_err(|e| anyhow::anyhow!("invalid --radius: {e}"))?
        .unwrap_or_default();
    let radii = match &radius {
        RadiusSpec::Auto(step) => prepared.auto_radii(*step)?,
        RadiusSpec::Default => vec![prepared.default_radius()],
        RadiusSpec::List(r) => r.clone(),
    };
    let sampling = Sampling {
        directions,
        radii,
        rolls: args.rolls,
    };
    sampling.validate()?;
    super::write_normals(args.score.normals_out.as_ref(), &prepared.cloud)?;
    let work = sampling.count() as f64
        * prepared.scene.total_points() as f64
        * super::evaluations_per_pose(&args.score);
    let bar = super::progress_bar(sampling.count(), work, quiet, "scoring");
    let progress = |done: usize| bar.set_position(done as u64);
    let mut map = match radius {
        RadiusSpec::Auto(step) => prepared.map_auto(directions, args.rolls, step, &progress)?,
        _ => prepared.map(&sampling, &progress)?,
    };
    bar.finish_and_clear();
    map.write(&args.out)?;
    if !quiet {
        println!("{}", super::summary_line(&map));
        println!(
            "wrote {} and {}",
            args.out.join("map.csv").display(),
            args.out.join("map.json").display()
        );
    }
    if !args.no_render {
        let p = &args.picture;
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
            p,
            &picture::with_occluded(
                picture::object_name(&args.cloud.cloud),
                map.results
                    .iter()
                    .filter(|r| r.status == graspmap::Status::Occluded)
                    .count() as u64,
            ),
            args.score.backend,
            args.score.adapter.as_deref(),
            &png,
        )?;
        if !quiet {
            println!("drew {} ({engine})", png.display());
        }
    }
    Ok(())
}
